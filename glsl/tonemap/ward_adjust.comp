#version 450
// Ward histogram adjustment (Ward, Rushmeier & Piatko 1997), as Radiance src/px/pcond3.c does it
// (mkcumf, cf, BLw, htcontrs, clampf, mkbrmap; the trimming revision) with pcond.c's check2do and
// linear fallback, then temporal adaptation of the result. Reads the log2 scene-luminance
// histogram of the `whiteout tonemap --json` layout, writes this frame's LUT, ceilings and
// exposure and the adapted ones that the tone-map pass applies.
// CPU twin: engine::techniques::tonemap::ward::{ward_f64, adapt_f64}
//
// One invocation runs the whole loop: at most 40 passes over at most MAX_BINS bins, and every
// pass depends on the last. Ward works in world brightness b = ln Lw, Lw = scene luminance ×
// luminance_scale (cd/m²), on the occupied bins kmin..kmax only (HISTRES = kmax − kmin + 1,
// Δb = w·ln 2); bin positions are carried as fractional bin indices x = HISTRES·(b − bwmin) /
// (bwmax − bwmin), which are exact at bin centres (x = i + 0.5) and spare f32 a cancellation.
// Non-finite values are caught with comparisons, never isnan(), which drivers may optimise away
// (techniques.md §C).
layout(local_size_x = 1) in;

#define MAX_BINS 1024
// Pass cap shared with the CPU (ward::MAX_ITERATIONS_CAP); with tolerance 2.5 % the loop cannot
// pass its own total test on a 40th pass, so the cap only bites for smaller tolerances.
#define HARD_MAX_ITERATIONS 40u
#define SANE_MAX 3.0e38
#define MIN_NORMAL 1.17549435e-38
#define LN2 0.693147181
#define LN10 2.302585093
// log10(1.148e-4): below it htcontrs is flat.
#define DARK_LOG10_LA (-3.940058112)

layout(push_constant) uniform Push {
    uint bins; float log2_min; float log2_max; float luminance_scale;
    float ld_max; float ld_min; uint human; uint max_iterations;
    float tolerance; uint reset; float speed_up; float speed_down;   // temporal adaptation (below)
    float dt; uint strict; uint pad1; uint pad2;   // strict: ward::WardLoop::Strict (1) or Radiance (0)
} pc;
layout(std430, set = 0, binding = 0) readonly buffer Counts { uint counts[]; };          // bins+1, counts[0] underflow
layout(std430, set = 0, binding = 1) buffer State {  // persistent across frames (temporal adaptation)
    float exposure;      // adapted exposure, display units per scene unit
    uint iterations;     // this frame's loop iterations
    uint fallback;       // 0 none, 1 linear
    float log2_average;  // this frame's
    float frame_exposure;// this frame's unadapted exposure
    uint valid;          // 1 once state holds a sane map
    uint pad_a; uint pad_b;
    float data[];        // data[0..bins) adapted lut, data[bins..2bins) this frame's ceilings, data[2bins..3bins) this frame's unadapted lut
} st;

shared float modhist[MAX_BINS];     // Ward's trimmed histogram (pcond3.c modhist)
shared float cumf[MAX_BINS + 1];    // its cumulative distribution (pcond3.c cumf)

// Sanitised settings (ward::sanitized): invalid values take their defaults.
float ld_max_s, ld_min_s, scale_s, tolerance_s;
uint max_iterations_s;
// Histogram layout: regular bin k >= 1 starts at log2_min + (k - 1)·w.
float w;
// Ward's histogram (pcond.c globals): occupied range, bwmin/bwmax (ln Lw at its outer edges),
// Bldmin/Bldmax (ln ld_min, ln ld_max), histot (original total T).
uint kmin, kmax, histres;
float bwmin, bwmax, bldmin, bldmax, histot;

// True for a finite positive value (NaN compares false).
bool positive(float v) {
    return v > 0.0 && v <= SANE_MAX;
}

// Sane LUT value for the adaptation: 0 <= v <= 3e38 (false for NaN and ±Inf).
bool sane(float v) {
    return v >= 0.0 && v <= SANE_MAX;
}

// Sane exposure: as sane(), and strictly positive.
bool sane_exposure(float v) {
    return v > 0.0 && v <= SANE_MAX;
}

// ward::sanitized: defaults 100 cd/m², ld_max/32, 100 cd/m² per unit, 2.5 %, passes 1..40.
void sanitize_settings() {
    ld_max_s = positive(pc.ld_max) ? pc.ld_max : 100.0;
    ld_min_s = positive(pc.ld_min) && pc.ld_min < ld_max_s ? pc.ld_min : ld_max_s / 32.0;
    scale_s = positive(pc.luminance_scale) ? pc.luminance_scale : 100.0;
    tolerance_s = pc.tolerance >= 0.0 && pc.tolerance <= SANE_MAX ? pc.tolerance : 0.025;
    max_iterations_s = clamp(pc.max_iterations, 1u, HARD_MAX_ITERATIONS);
}

// log2 scene luminance at the centre / lower edge of regular bin k (k >= 1).
float centre_log2(uint k) {
    return pc.log2_min + (float(k) - 0.5) * w;
}
float lower_log2(uint k) {
    return pc.log2_min + float(k - 1u) * w;
}

// htcontrs in log form: log10 ΔLt (Ferwerda et al. 1996) of l = log10 La. The published fit steps
// down 2.7 % at l = −1.44 and 0.7 % at l = 1.9; kept as Ferwerda wrote it.
float log10_threshold(float l) {
    if (!(l >= DARK_LOG10_LA)) {
        return -2.86;
    } else if (l < -1.44) {
        return pow(max(0.405 * l + 1.6, 0.0), 2.18) - 2.86;    // rods; base >= 0.0043 here
    } else if (l < -0.0184) {
        return l - 0.395;
    } else if (l < 1.9) {
        return pow(0.249 * l + 0.65, 2.7) - 0.72;              // cones
    }
    return l - 1.255;
}

// First and last regular bins with a count, histot, and the count-weighted mean centre log2
// (pcond.c bwavg in scene log2 units). False when no regular bin has a count.
bool scan_counts(out float log2_avg) {
    bool any = false;
    float sum = 0.0;
    histot = 0.0;
    kmin = 0u;
    kmax = 0u;
    for (uint k = 1u; k <= pc.bins; k++) {
        float c = float(counts[k]);
        if (c > 0.0) {
            kmin = any ? kmin : k;
            kmax = k;
            any = true;
            sum += c * centre_log2(k);
            histot += c;
        }
    }
    log2_avg = any ? sum / histot : 0.0;
    return any;
}

// pcond.c's linear map (without DO_HSENS), in display units per scene unit:
// (Ld_mid / Lw_mean)·scale / ld_max, Ld_mid = √(ld_min·ld_max), Lw_mean = 2^log2_avg·scale.
float linear_exposure(float log2_avg) {
    float ld_mid = exp(0.5 * (log(ld_min_s) + log(ld_max_s)));
    float e = ld_mid / (ld_max_s * exp2(log2_avg));
    return e > 0.0 ? min(e, SANE_MAX) : MIN_NORMAL;
}

// mkcumf: cumf[i] = Σ_{j<i} modhist[j] / mhistot, cumf[HISTRES] = 1; returns mhistot.
float mkcumf() {
    float mhistot = 0.0;
    for (uint i = 0u; i < histres; i++) {
        mhistot += modhist[i];
    }
    float inv = mhistot > 0.0 ? 1.0 / mhistot : 0.0;
    float sum = 0.0;
    for (uint i = 0u; i < histres; i++) {
        cumf[i] = sum * inv;
        sum += modhist[i];
    }
    cumf[histres] = 1.0;
    return mhistot;
}

// cf: the CDF interpolated at fractional bin index x, clamped so it never reads past
// cumf[HISTRES].
float cf(float x) {
    x = clamp(x, 0.0, float(histres));
    uint i = min(uint(floor(x)), histres - 1u);
    float t = x - float(i);
    return cumf[i] * (1.0 - t) + cumf[i + 1u] * t;
}

// BLw at fractional index x: ln Ld. b <= bwmin (and NaN) -> ln ld_min, b >= bwmax -> ln ld_max,
// else ln ld_min + cf(b)·(ln ld_max − ln ld_min).
float blw_index(float x) {
    if (!(x > 0.0)) {
        return bldmin;
    } else if (x >= float(histres)) {
        return bldmax;
    }
    return bldmin + cf(x) * (bldmax - bldmin);
}

// ln clampf(Lw), b = ln Lw at index x: ln of [ΔLt(Ld)/ΔLt(Lw)]·Lw/(Ld·(ln ld_max − ln ld_min)),
// Ld = exp(BLw(Lw)) under the current CDF. In logs so nothing over- or underflows.
float ln_clampf(float b, float x) {
    float bld = blw_index(x);
    float ln_ratio = LN10 * (log10_threshold(bld / LN10) - log10_threshold(b / LN10));
    return ln_ratio + b - bld - log(bldmax - bldmin);
}

// One clipping pass of mkbrmap: Tr = mhistot·(bwmax − bwmin)/HISTRES, each bin clipped to its
// ceiling (Linear: Tr/(ln ld_max − ln ld_min); Human: Tr·clampf), the ceiling (capped at mhistot,
// which trims the same) written to the overlay; returns the total trimmed.
float trim_pass(float mhistot) {
    float s = (bwmax - bwmin) / float(histres);
    float tr = mhistot * s;
    float trimmings = 0.0;
    for (uint i = 0u; i < histres; i++) {
        float c = pc.human != 0u
            ? tr * exp(ln_clampf(bwmin + (float(i) + 0.5) * s, float(i) + 0.5))
            : tr / (bldmax - bldmin);
        c = min(c, mhistot);
        st.data[pc.bins + kmin - 1u + i] = c;
        if (modhist[i] > c) {
            trimmings += modhist[i] - c;
            modhist[i] = c;
        }
    }
    return trimmings;
}

// mkbrmap: trim to the ceilings until the trimmings are within tolerance. Fails (false) when
// less than tolerance·T is left after a pass's mkcumf (pcond3.c's −1), or when the pass cap is
// reached with trimmings still above tolerance. Radiance's loop (strict = 0) stops when a pass
// trims at most tolerance·T of the original total and maps with the CDF from before that trim;
// the strict loop stops when a pass trims at most tolerance of the total left after it, and
// rebuilds the CDF from the trimmed histogram (ward::WardLoop).
bool mkbrmap(out uint iterations) {
    for (uint i = 0u; i < histres; i++) {
        modhist[i] = float(counts[kmin + i]);
    }
    float limit = histot * tolerance_s;
    iterations = 0u;
    for (;;) {
        iterations++;
        float mhistot = mkcumf();
        if (mhistot <= limit) {
            return false;
        }
        float trimmings = trim_pass(mhistot);
        if (pc.strict != 0u ? trimmings <= tolerance_s * (mhistot - trimmings) : trimmings <= limit) {
            if (pc.strict != 0u) {
                mkcumf();
            }
            return true;
        }
        if (iterations >= max_iterations_s) {
            return false;
        }
    }
    return false;
}

// Safety net on each finished LUT value (ward::finish_lut): NaN -> 0, clamp to [0, 1], running
// maximum so the LUT is non-decreasing whatever the rounding.
float finish(float v, inout float floor_v) {
    v = v >= 0.0 ? min(v, 1.0) : 0.0;
    floor_v = max(v, floor_v);
    return floor_v;
}

// This frame's linear map: lut[k−1] = min(1, L_centre(k)·exposure), no ceilings.
void write_linear(float exposure) {
    float floor_v = 0.0;
    for (uint k = 1u; k <= pc.bins; k++) {
        st.data[2u * pc.bins + k - 1u] = finish(exp2(centre_log2(k)) * exposure, floor_v);
        st.data[pc.bins + k - 1u] = 0.0;
    }
}

// This frame's histogram-adjusted map, BLw of each bin centre under the final CDF: Ld/ld_max.
// Ceilings outside the occupied range are 0.
void write_ward() {
    float floor_v = 0.0;
    for (uint k = 1u; k <= pc.bins; k++) {
        float x = float(int(k) - int(kmin)) + 0.5;
        st.data[2u * pc.bins + k - 1u] = finish(exp(blw_index(x) - bldmax), floor_v);
        if (k < kmin || k > kmax) {
            st.data[pc.bins + k - 1u] = 0.0;
        }
    }
}

// Sets up Ward's histogram over kmin..kmax and reports whether its range already fits the
// display (check2do: bwmax − bwmin <= ln(ld_max/ld_min); covers one occupied bin).
bool fits_display() {
    float ln_scale = log(scale_s);
    histres = kmax - kmin + 1u;
    bwmin = ln_scale + LN2 * lower_log2(kmin);
    bwmax = ln_scale + LN2 * lower_log2(kmax + 1u);
    bldmin = log(ld_min_s);
    bldmax = log(ld_max_s);
    return bwmax - bwmin <= bldmax - bldmin;
}

// Computes this frame's map into data[bins..3bins) and the header; returns its exposure.
float frame_map() {
    float log2_avg = 0.0;
    uint iterations = 0u;
    bool ward = false;
    float exposure = 1.0;
    if (scan_counts(log2_avg)) {
        exposure = linear_exposure(log2_avg);
        // A histogram wider than the shared arrays cannot run the loop: linear.
        if (!fits_display() && histres <= MAX_BINS) {
            ward = mkbrmap(iterations);
        }
    }
    if (ward) {
        write_ward();
        float x_avg = (log2_avg - lower_log2(kmin)) / w;
        float e = exp(blw_index(x_avg) - bldmax) / exp2(log2_avg);
        exposure = e > 0.0 ? min(e, SANE_MAX) : MIN_NORMAL;
    } else {
        write_linear(exposure);
    }
    st.iterations = iterations;
    st.fallback = ward ? 0u : 1u;
    st.log2_average = log2_avg;
    st.frame_exposure = exposure;
    return exposure;
}

// a = 1 − exp(−speed·dt), the fraction of the log2 distance covered this frame; [0, 1], NaN -> 0.
float adapt_factor(float speed) {
    float a = 1.0 - exp(-(speed * pc.dt));
    return a >= 0.0 ? min(a, 1.0) : 0.0;
}

// One entry's step in log2 space towards a sane target, clamped between old and target so it
// never overshoots; a = 0 keeps the old value exactly.
float adapt_value(float cur, float target, float up, float down) {
    float t = log2(max(target, 1e-30));
    float c = log2(max(cur, 1e-30));
    float a = t > c ? up : down;
    if (!(a > 0.0)) {
        return cur;
    }
    return clamp(exp2(c + (t - c) * a), min(cur, target), max(cur, target));
}

// Temporal adaptation (ward::adapt_f64). If reset, or the state is not valid, or any stored value
// is not sane, the frame is copied in (a non-sane frame value keeps a sane old one, else 0 / 1,
// and leaves valid = 0 so the next frame copies again). Otherwise every entry moves in log2 space
// at speed_up or speed_down per second; a non-sane frame value leaves its entry unchanged, so one
// NaN frame cannot poison the state. The host resets when bins changes.
void adapt(float frame_exposure) {
    bool stale = pc.reset != 0u || st.valid == 0u || !sane_exposure(st.exposure);
    for (uint k = 0u; k < pc.bins && !stale; k++) {
        stale = !sane(st.data[k]);
    }
    if (stale) {
        bool all_sane = sane_exposure(frame_exposure);
        st.exposure = all_sane ? frame_exposure : (sane_exposure(st.exposure) ? st.exposure : 1.0);
        for (uint k = 0u; k < pc.bins; k++) {
            float f = st.data[2u * pc.bins + k];
            all_sane = all_sane && sane(f);
            st.data[k] = sane(f) ? f : (sane(st.data[k]) ? st.data[k] : 0.0);
        }
        st.valid = all_sane ? 1u : 0u;
        return;
    }
    float up = adapt_factor(pc.speed_up);
    float down = adapt_factor(pc.speed_down);
    for (uint k = 0u; k < pc.bins; k++) {
        float f = st.data[2u * pc.bins + k];
        if (sane(f)) {
            st.data[k] = adapt_value(st.data[k], f, up, down);
        }
    }
    if (sane_exposure(frame_exposure)) {
        st.exposure = adapt_value(st.exposure, frame_exposure, up, down);
    }
    st.valid = 1u;
}

void main() {
    sanitize_settings();
    w = pc.bins > 0u ? (pc.log2_max - pc.log2_min) / float(pc.bins) : 0.0;
    bool layout_ok = w > 0.0 && w <= SANE_MAX && abs(pc.log2_min) <= SANE_MAX;
    float exposure = 1.0;
    if (layout_ok) {
        exposure = frame_map();
    } else {
        // No sane bins (ward::degenerate_result): linear, all-zero LUT, exposure 1.
        for (uint k = 0u; k < pc.bins; k++) {
            st.data[pc.bins + k] = 0.0;
            st.data[2u * pc.bins + k] = 0.0;
        }
        st.iterations = 0u;
        st.fallback = 1u;
        st.log2_average = 0.0;
        st.frame_exposure = 1.0;
    }
    adapt(exposure);
}
