//! The GPUs `whiteout gpu-model` knows, from AMD's public product pages and spec sheets
//! (`docs/gpu-model.md` cites each). The clock is the boost clock, the highest the card
//! advertises, so that every time derived from it is a lower bound.

/// One GPU's public figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gpu {
    /// The `--gpu` name.
    pub name: &'static str,
    pub marketing: &'static str,
    /// RADV's family for its compile-only device (`RADV_FORCE_FAMILY`).
    pub family: &'static str,
    pub compute_units: u32,
    pub simds_per_cu: u32,
    /// The SIMD's native wave size (RDNA runs wave32 natively and wave64 in two passes; GCN
    /// runs wave64 on SIMD16 over four cycles).
    pub wave_size: u32,
    pub boost_clock_mhz: f64,
    /// Peak DRAM bandwidth, GB/s (10⁹ bytes a second).
    pub bandwidth_gb_s: f64,
    pub rops: u32,
}

pub const GPUS: [Gpu; 3] = [
    // RDNA 2, Navi 21 XT: 72 CUs (36 WGPs), 2 SIMD32 per CU, boost 2250 MHz, 16 GB GDDR6 on a
    // 256-bit bus at 16 Gbps (512 GB/s), 128 ROPs.
    Gpu { name: "rx6800xt", marketing: "AMD Radeon RX 6800 XT", family: "navi21", compute_units: 72, simds_per_cu: 2, wave_size: 32, boost_clock_mhz: 2250.0, bandwidth_gb_s: 512.0, rops: 128 },
    // RDNA 3, Navi 31 XTX: 96 CUs, 2 SIMD32 per CU, boost 2500 MHz, 24 GB GDDR6 on a 384-bit
    // bus at 20 Gbps (960 GB/s), 192 ROPs.
    Gpu { name: "rx7900xtx", marketing: "AMD Radeon RX 7900 XTX", family: "gfx1100", compute_units: 96, simds_per_cu: 2, wave_size: 32, boost_clock_mhz: 2500.0, bandwidth_gb_s: 960.0, rops: 192 },
    // GCN 4, Polaris 20 XTX (the Polaris 10 design; RADV's family polaris10): 36 CUs, 4 SIMD16
    // per CU, boost 1340 MHz, 8 GB GDDR5 on a 256-bit bus at 8 Gbps (256 GB/s), 32 ROPs.
    Gpu { name: "rx580", marketing: "AMD Radeon RX 580", family: "polaris10", compute_units: 36, simds_per_cu: 4, wave_size: 64, boost_clock_mhz: 1340.0, bandwidth_gb_s: 256.0, rops: 32 },
];

/// The GPU named by `--gpu`, or one error listing the known ones.
pub fn by_name(name: &str) -> anyhow::Result<Gpu> {
    GPUS.iter().copied().find(|g| g.name == name).ok_or_else(|| {
        let known: Vec<&str> = GPUS.iter().map(|g| g.name).collect();
        anyhow::anyhow!("unknown --gpu {name:?}; known: {}", known.join(", "))
    })
}

impl Gpu {
    /// Cycles a second.
    pub fn clock_hz(&self) -> f64 {
        self.boost_clock_mhz * 1e6
    }

    pub fn simds(&self) -> f64 {
        f64::from(self.compute_units * self.simds_per_cu)
    }
}
