//! A scene's sky as light: its equirectangular EXR with the sun painted out (when asked) and the
//! sun as a directional light. Loaded once per scene; the `sky` pass draws the texture, the
//! `Frame` block takes the sun as a light, and PRT adds it to its SH as a cone.
#![deny(unsafe_code)]
use crate::lighting::{extract_sun, EquirectImage, SunExtraction, SunSettings};
use crate::assets::load_exr_rgb;
use crate::error::Result;
use crate::scene::{Light, LightKind, Sky};

pub struct SkyLight {
    /// The sky as drawn: the EXR, with the sun's region painted down when it was extracted.
    pub image: EquirectImage,
    pub sun: Option<SunExtraction>,
    pub intensity: f32,
}

impl SkyLight {
    pub fn load(sky: &Sky) -> Result<Self> {
        // The asset error names the file already.
        let rgb = load_exr_rgb(&sky.exr)?;
        let mut image = EquirectImage { width: rgb.width, height: rgb.height, data: rgb.data };
        let mut sun = None;
        if sky.extract_sun {
            let settings = SunSettings { threshold_k: sky.sun_threshold, ..SunSettings::default() };
            if let Some((painted, s)) = extract_sun(&image, &settings) {
                image = painted;
                sun = Some(s);
            }
        }
        Ok(SkyLight { image, sun, intensity: sky.intensity })
    }

    /// The extracted sun as a directional light of the `Frame` block, scaled like the sky.
    pub fn sun_light(&self) -> Option<Light> {
        self.sun.as_ref().map(|s| Light {
            kind: LightKind::Directional,
            color: s.irradiance.map(|e| e as f32 * self.intensity),
            intensity: 1.0,
            direction: Some(s.direction.map(|d| d as f32)),
            position: None,
            spot_inner_deg: 0.0,
            spot_outer_deg: 0.0,
        })
    }
}
