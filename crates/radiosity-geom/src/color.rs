//! Luminance of linear RGB.

use glam::DVec3;

use crate::Vector;

/// The Rec. 709 (sRGB) luminance weights of linear red, green and blue. In f32 they are
/// these literals' own f32 values (a test checks it), so both precisions weigh alike.
pub const LUMINANCE: DVec3 = DVec3::new(0.2126, 0.7152, 0.0722);

/// Rec. 709 luminance of linear RGB, in the colour's precision: `rgb · LUMINANCE`.
#[inline]
pub fn luminance<V: Vector>(rgb: V) -> V::Scalar {
    rgb.dot(V::from_dvec3(LUMINANCE))
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use super::*;

    #[test]
    fn the_f32_weights_are_the_f32_literals() {
        let w = LUMINANCE.as_vec3();
        assert_eq!(w.x.to_bits(), 0.2126f32.to_bits());
        assert_eq!(w.y.to_bits(), 0.7152f32.to_bits());
        assert_eq!(w.z.to_bits(), 0.0722f32.to_bits());
        let c = Vec3::new(0.3, 1.7, 0.01);
        let expected = c.dot(Vec3::new(0.2126, 0.7152, 0.0722));
        assert_eq!(luminance(c).to_bits(), expected.to_bits());
    }

    #[test]
    fn white_has_luminance_one() {
        assert!((luminance(DVec3::ONE) - 1.0).abs() < 1e-15);
        assert!((luminance(Vec3::ONE) - 1.0).abs() < 1e-6);
    }
}
