//! Ringing windows for truncated SH series (Patapom/GodComplex `SH.cpp`; Sloan, "Stupid SH
//! Tricks"): a per-band factor applied to radiance or transfer — not to convolved irradiance,
//! where a window can deepen the negative lobe (techniques.md §C).
use std::f64::consts::PI;

/// Which window, the knob `[prt] window`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RingingWindow {
    #[default]
    None,
    /// ½(1 + cos(πl/w)), w = order.
    Hann,
    /// Lanczos σ: sin(πl/order)/(πl/order).
    Lanczos,
}

impl RingingWindow {
    /// The factor of band l for a series of `order` bands.
    pub fn factor(self, l: usize, order: usize) -> f64 {
        let w = order as f64;
        let x = PI * l as f64 / w;
        match self {
            RingingWindow::None => 1.0,
            RingingWindow::Hann => 0.5 * (1.0 + x.cos()),
            RingingWindow::Lanczos => if l == 0 { 1.0 } else { x.sin() / x },
        }
    }

    /// The factors of all `order` bands.
    pub fn factors(self, order: usize) -> Vec<f64> {
        (0..order).map(|l| self.factor(l, order)).collect()
    }

    /// Applies the window to coefficients, band by band.
    pub fn apply(self, coeffs: &mut [[f64; 3]]) {
        let order = (coeffs.len() as f64).sqrt() as usize;
        for (i, c) in coeffs.iter_mut().enumerate() {
            let f = self.factor(super::basis::band_of(i), order);
            *c = c.map(|v| v * f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::basis::eval_basis;

    /// The radiance series of a delta light at +z, windowed: its most negative value over θ.
    fn delta_min(order: usize, w: RingingWindow) -> f64 {
        // The delta's coefficients are Y_i(z); the series is Σ_l (2l+1)/(4π)·f_l·P_l(cosθ).
        let peak: f64 = (0..order).map(|l| (2 * l + 1) as f64 / (4.0 * PI) * w.factor(l, order)).sum();
        (0..2000)
            .map(|k| {
                let c = -1.0 + 2.0 * k as f64 / 1999.0;
                let d = [(1.0 - c * c).sqrt(), 0.0, c];
                let y = eval_basis(order, d);
                let y0 = eval_basis(order, [0.0, 0.0, 1.0]);
                y.iter().zip(&y0).enumerate().map(|(i, (a, b))| a * b * w.factor(crate::sh::basis::band_of(i), order)).sum::<f64>() / peak
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn windows_reduce_the_negative_lobe_of_a_delta_light() {
        // techniques.md §C: L3 radiance rings to −25 % of its peak; Hann(w = L+1) gives −4.6 %,
        // Lanczos −6.9 % (by this page's conventions the window width is the band count).
        let none = delta_min(4, RingingWindow::None);
        let hann = delta_min(4, RingingWindow::Hann);
        let lanczos = delta_min(4, RingingWindow::Lanczos);
        assert!(none < -0.2, "unwindowed min {none}");
        assert!(hann > none && lanczos > none, "hann {hann} lanczos {lanczos} none {none}");
        assert!(hann.abs() < 0.5 * none.abs() && lanczos.abs() < 0.5 * none.abs());
    }
}
