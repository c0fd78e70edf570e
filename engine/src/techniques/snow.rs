//! Snow that accumulates (a demo in the talk): an amount that grows while it snows — from the
//! `[snow]` block's rate, or from the scene's snow emitters' flakes — deposited by slope and an
//! up-facing term on everything the forward lighting shades: the terrain, the hero's
//! shoulders, the tops of props. The amount is a closed form of the simulated time
//! (t = k / fps), so a capture at frame k is the same whichever frame it starts from; a shot
//! script may set it (`snow`). The shaders read it from the Frame block (`fog.y`) and cover
//! with `snow_cover` (`glsl/include/snow.glsl`), the f64 twin of which is [`cover_f64`].
#![deny(unsafe_code)]
use crate::scene::Snow;

/// The snow amount at simulated time `t` (`Snow::amount_at`, kept with the scene block so the
/// Frame block's builder reads it without depending on techniques).
pub fn amount_at(s: &Snow, t: f64, script: Option<f32>) -> f32 {
    s.amount_at(t, script)
}

/// n·up below which snow slides off (the angle of repose of fresh snow, about 50° from level)
/// and above which it lies undisturbed.
/// (The f32 values the shader's constants round to, so the twin computes from the same ones.)
pub const SLIDE: f64 = 0.64_f32 as f64;
pub const REST: f64 = 0.82_f32 as f64;

/// How much of a surface with normal·up `up` the `amount` of snow covers, in [0, 1]: the
/// deposit is proportional to the up-facing flux (`up`) and to the amount, twice over so a
/// full amount buries level ground, and it stays only where the slope holds it
/// (smoothstep from `SLIDE` to `REST`). A vertical or downward face gets none.
pub fn cover_f64(up: f64, amount: f64) -> f64 {
    if !(up > 0.0) || !(amount > 0.0) {
        return 0.0;
    }
    let t = ((up - SLIDE) / (REST - SLIDE)).clamp(0.0, 1.0);
    let hold = t * t * (3.0 - 2.0 * t);
    (2.0 * amount.min(1.0) * up).min(1.0) * hold
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Snow = Snow { start: 0.1, rate: 0.05, max: 0.9, from_emitters: false };

    #[test]
    fn accumulation_grows_while_it_snows_and_stops_at_the_most() {
        let mut last = 0.0;
        for k in 0..600 {
            let a = amount_at(&S, k as f64 / 30.0, None);
            assert!(a >= last, "frame {k}: {a} < {last}");
            last = a;
        }
        assert_eq!(amount_at(&S, 0.0, None), 0.1);
        assert_eq!(amount_at(&S, 1e6, None), 0.9);
        assert_eq!(amount_at(&S, f64::NAN, None), 0.1, "a NaN time is the start");
        assert_eq!(amount_at(&S, 3.0, Some(0.4)), 0.4, "a script sets it");
        assert_eq!(amount_at(&S, 3.0, Some(f32::NAN)), amount_at(&S, 3.0, None), "a NaN from a script is ignored");
    }

    #[test]
    fn a_vertical_face_gets_none_and_cover_grows_with_amount_and_up() {
        for a in [0.0, 0.3, 1.0] {
            assert_eq!(cover_f64(0.0, a), 0.0);
            assert_eq!(cover_f64(-1.0, a), 0.0);
            assert_eq!(cover_f64(0.5, a), 0.0, "steeper than the angle of repose");
        }
        assert_eq!(cover_f64(1.0, 1.0), 1.0);
        let mut rng = crate::rng::XorShift64(3);
        for _ in 0..10_000 {
            let (up, a) = (rng.next_f64(), rng.next_f64());
            let c = cover_f64(up, a);
            assert!((0.0..=1.0).contains(&c));
            assert!(cover_f64(up, (a + 0.05).min(1.0)) >= c && cover_f64((up + 0.05).min(1.0), a) >= c);
        }
    }
}
