//! Instruction classes counted from ACO's disassembly (GCN/RDNA ISA, one instruction a line).
//!
//! The classes, by mnemonic:
//! - **VALU**: `v_*` (vector ALU, interpolation included); **transcendental** is the subset
//!   `v_exp_*`, `v_log_*`, `v_rcp_*`, `v_rsq_*`, `v_sqrt_*`, `v_sin_*`, `v_cos_*` (the
//!   quarter-rate unit on RDNA, the "t" of R600's VLIW5);
//! - **SALU**: `s_*` that neither touch memory (`s_load_*`, `s_buffer_load_*`, `s_store_*`,
//!   `s_dcache_*` … are **SMEM**) nor only steer the program (`s_waitcnt*`, `s_nop`,
//!   `s_branch`, `s_cbranch_*`, `s_endpgm`, `s_sendmsg`, `s_barrier`, `s_clause`,
//!   `s_delay_alu` … are **control**);
//! - **texture**: `image_sample*`, `image_gather*`, `image_load*`;
//! - **memory**: `buffer_*`, `tbuffer_*`, `global_*`, `flat_*`, `scratch_*` and image stores
//!   and atomics (`image_store*`, `image_atomic*`);
//! - **LDS**: `ds_*`, and GFX11's `lds_param_load` / `lds_direct_load`;
//! - **exports**: `exp` (colour, depth, position and parameter exports).
//!
//! ALU:Tex is VALU ÷ texture: the vector work per texture instruction, the quantity the seed's
//! 13:1 counts (R600 had no scalar unit, so its ALU was all per-pixel).

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct IsaCounts {
    pub valu: u32,
    pub salu: u32,
    pub transcendental: u32,
    pub texture: u32,
    pub memory: u32,
    pub smem: u32,
    pub lds: u32,
    pub exports: u32,
    pub control: u32,
    /// Every instruction line.
    pub total: u32,
}

impl IsaCounts {
    /// VALU ÷ texture, `None` without texture instructions.
    pub fn alu_tex(&self) -> Option<f64> {
        (self.texture > 0).then(|| f64::from(self.valu) / f64::from(self.texture))
    }

    pub fn add(&mut self, o: &IsaCounts) {
        self.valu += o.valu;
        self.salu += o.salu;
        self.transcendental += o.transcendental;
        self.texture += o.texture;
        self.memory += o.memory;
        self.smem += o.smem;
        self.lds += o.lds;
        self.exports += o.exports;
        self.control += o.control;
        self.total += o.total;
    }
}

const TRANSCENDENTAL: [&str; 7] = ["v_exp_", "v_log_", "v_rcp_", "v_rsq_", "v_sqrt_", "v_sin_", "v_cos_"];
const SMEM: [&str; 8] = ["s_load_", "s_buffer_load_", "s_store_", "s_buffer_store_", "s_dcache_", "s_atomic_", "s_scratch_", "s_memtime"];
const CONTROL: [&str; 24] = [
    "s_waitcnt", "s_nop", "s_endpgm", "s_branch", "s_cbranch_", "s_setpc_", "s_swappc_", "s_getpc_", "s_sendmsg", "s_barrier",
    "s_setprio", "s_inst_prefetch", "s_clause", "s_delay_alu", "s_sleep", "s_code_end", "s_icache_inv", "s_wait_idle", "s_trap",
    "s_setkill", "s_sethalt", "s_ttracedata", "s_memrealtime", "s_gl1_inv",
];
const MEMORY: [&str; 7] = ["buffer_", "tbuffer_", "global_", "flat_", "scratch_", "image_store", "image_atomic"];
const TEXTURE: [&str; 3] = ["image_sample", "image_gather", "image_load"];

/// The mnemonic of a disassembly line, or `None` for labels, comments and blank lines.
fn mnemonic(line: &str) -> Option<&str> {
    let line = line.trim();
    if line.is_empty() || line.starts_with(';') || line.starts_with("//") || line.ends_with(':') {
        return None;
    }
    let word = line.split_whitespace().next()?;
    let looks_like_op = word.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    (looks_like_op && !word.starts_with("BB")).then_some(word)
}

fn starts_any(m: &str, prefixes: &[&str]) -> bool {
    prefixes.iter().any(|p| m.starts_with(p))
}

/// Counts the instruction classes of one executable's disassembly.
pub fn count(isa: &str) -> IsaCounts {
    let mut c = IsaCounts::default();
    for m in isa.lines().filter_map(mnemonic) {
        c.total += 1;
        if m.starts_with("v_") {
            c.valu += 1;
            c.transcendental += u32::from(starts_any(m, &TRANSCENDENTAL));
        } else if starts_any(m, &SMEM) {
            c.smem += 1;
        } else if starts_any(m, &CONTROL) {
            c.control += 1;
        } else if m.starts_with("s_") {
            c.salu += 1;
        } else if starts_any(m, &TEXTURE) {
            c.texture += 1;
        } else if starts_any(m, &MEMORY) {
            c.memory += 1;
        } else if m.starts_with("ds_") || m.starts_with("lds_") {
            c.lds += 1;
        } else if m == "exp" || m == "export" {
            c.exports += 1;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_class_is_counted_from_a_disassembly() {
        let isa = "\
BB0:
\ts_load_dwordx4 s[0:3], s[4:5], 0x0                          ; f4080002 fa000000
\ts_waitcnt lgkmcnt(0)                                        ; bf8cc07f
\tv_mul_f32_e32 v0, v1, v2                                    ; 10000501
\tv_exp_f32_e32 v3, v0                                        ; 7e064b00
\tv_rsq_f32_e32 v4, v0                                        ; 7e085d00
\ts_and_b32 s0, s1, s2                                        ; 87000201
\timage_sample v[0:3], v[4:5], s[0:7], s[8:11] dmask:0xf dim:SQ_RSRC_IMG_2D
\timage_gather4 v[0:3], v[4:5], s[0:7], s[8:11] dmask:0x1
\timage_load v[0:3], v[4:5], s[0:7] dmask:0xf dim:SQ_RSRC_IMG_2D
\timage_store v[0:3], v[4:5], s[0:7] dmask:0xf
\tbuffer_load_dword v1, v2, s[0:3], 0 offen
\tglobal_store_dword v[0:1], v2, off
\tscratch_load_dword v5, off, s0
\tds_read_b32 v1, v2
\texp mrt0 v0, v1, v2, v3 done vm
\ts_endpgm
";
        let c = count(isa);
        assert_eq!((c.valu, c.transcendental, c.salu, c.smem, c.control), (3, 2, 1, 1, 2));
        assert_eq!((c.texture, c.memory, c.lds, c.exports), (3, 4, 1, 1));
        assert_eq!(c.total, 16);
        assert_eq!(c.alu_tex(), Some(1.0));
    }

    #[test]
    fn no_texture_has_no_ratio() {
        assert_eq!(count("\tv_add_f32 v0, v1, v2\n\ts_endpgm\n").alu_tex(), None);
    }
}
