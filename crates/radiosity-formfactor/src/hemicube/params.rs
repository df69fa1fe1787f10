//! The hemicube's settings, their presets and ranges, and the constants that tune where it
//! trusts the z-buffer, rays or reciprocity.

use crate::Result;
use crate::error::{check_at_most, check_parameter};

/// Settings of the hemicube estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HemicubeParams {
    /// Pixels across the top face (even, at least 8); side faces are this wide and half as tall.
    pub resolution: u32,
    /// Seed of the random rotation about the shooter's normal, drawn anew for every patch, and of
    /// the near-field visibility rays.
    pub seed: u64,
    /// Receivers closer to the shooter's centre than this many shooter radii are in its near
    /// field: their visible fraction comes from stratified rays to the whole shooter instead of
    /// the z-buffer seen from its centre (point-source shadows are worst there). Every receiver
    /// gets the exact unoccluded point-to-polygon form factor whatever this is; 0 uses the
    /// z-buffer everywhere.
    pub near_field_radii: f32,
    /// Visibility rays per near-field receiver (rounded up to a square grid of strata on the
    /// shooter); 0 treats the near field as unoccluded.
    pub near_field_rays: u32,
    /// For receivers far from the shooter (5 shooter radii), take the classic hemicube value
    /// through reciprocity, F_ji = F_ij·A_i/A_j with F_ij the delta form factors of the pixels
    /// that show element j, instead of the exact point-to-polygon form factor times the
    /// fraction seen: no exact form factor and no ray for them, noisier per element, unbiased
    /// over the random rotations. Receivers no pixel shows take 0 this shot (their share of the
    /// pixels went to their neighbours), which keeps the shot's power whole; giving them the
    /// exact value instead mixes two estimates and costs a ray each for no gain in accuracy
    /// (`docs/performance.md#design-notes-radiosity-formfactor`).
    /// The solver uses it for weak shots, whose noise averages out over many. Needs receivers
    /// at element centres (others take the exact value). Receivers in groups
    /// ([`crate::GroupLinks`]) take their exact values still, whether or not it is set; with it,
    /// a far group no pixel shows gets nothing instead of a ray per element, and a far group
    /// shown whole needs no look-up per element.
    pub reciprocity: bool,
    /// Hemicubes per side of the shooter. With `k` above 1 the shooter is cut into `k × k`
    /// parts along its first edge and the edge across it; each part renders its own hemicube
    /// from its centre (a part of a shooter with dark parts, [`crate::Shooter::with_dark_parts`],
    /// from the centre of its own open part; a part wholly dark is left out), and a receiver's
    /// form factor is the sum of the parts' (the exact values add up over a partition). One
    /// eye sees shadows as a point light at the centre casts them, so a shooter large against
    /// its distance to what it lights needs more (see the crate documentation). Each eye
    /// costs a rendering.
    /// 0 (the default) chooses: one hemicube from the centre, then, if the shooter's radius
    /// times the mean inverse distance of what it lights exceeds [`AUTO_EYE_ANGLE`], as many
    /// eyes as bring each part within it (at most [`AUTO_MAX_EYES`] per side). Shooters with
    /// an eye of their own and no dark parts ([`crate::Shooter::with_eye`]), of more than 28
    /// vertices (or dark parts of more than 28), or shooting to receivers in groups use one
    /// eye. At most 8.
    pub eyes: u32,
}

impl HemicubeParams {
    /// 128 pixels across, one eye: aliasing of small, distant elements shows, and shadows are
    /// a point light's.
    pub const fn draft() -> Self {
        Self {
            resolution: 128,
            seed: 0x4e41_cbe5,
            near_field_radii: DEFAULT_NEAR_FIELD_RADII,
            near_field_rays: 4,
            reciprocity: false,
            eyes: 1,
        }
    }

    /// 512 pixels across, automatic eyes.
    pub const fn high() -> Self {
        Self {
            resolution: 512,
            seed: 0x4e41_cbe5,
            near_field_radii: DEFAULT_NEAR_FIELD_RADII,
            near_field_rays: 64,
            reciprocity: false,
            eyes: 0,
        }
    }

    /// Checks the settings' ranges.
    pub fn validate(&self) -> Result<()> {
        let radii = self.near_field_radii;
        let in_range = (0.0..=1e3).contains(&radii);
        check_parameter("hemicube near-field radii", radii, in_range)?;
        check_at_most("hemicube near-field rays", self.near_field_rays, 1 << 20)?;
        check_at_most("hemicube eyes", self.eyes, 8)?;
        let side = self.resolution;
        let in_range = (8..=8192).contains(&side) && side.is_multiple_of(2);
        check_parameter("hemicube resolution", side, in_range)
    }
}

impl Default for HemicubeParams {
    /// 256 pixels across the top face, automatic eyes.
    fn default() -> Self {
        Self {
            resolution: 256,
            seed: 0x4e41_cbe5,
            near_field_radii: DEFAULT_NEAR_FIELD_RADII,
            near_field_rays: 16,
            reciprocity: false,
            eyes: 0,
        }
    }
}

/// With automatic eyes ([`HemicubeParams::eyes`] 0), the most each eye's part may measure,
/// radius times the mean inverse distance of what it lights (the pixels' inverse depths
/// weighted by their delta form factors, which reads up to √3 high at a face's corner): a tenth
/// of a radian, as one eye's error grows as the square of this angle.
pub const AUTO_EYE_ANGLE: f32 = 0.1;

/// With automatic eyes, the most per side (16 renderings).
pub const AUTO_MAX_EYES: u32 = 4;

/// The default near field, in shooter radii (see [`HemicubeParams::near_field_radii`]). Within
/// 2 radii the shooter's bounding sphere spans more than 60° seen from a receiver, so visibility
/// from its centre stands poorly for visibility of the whole; beyond, the z-buffer is used. The
/// receivers within reach are few (on a surface through the shooter, a disc of about 2π shooter
/// areas), so the rays cost little next to the rendering.
pub const DEFAULT_NEAR_FIELD_RADII: f32 = 2.0;

/// How many times deeper the near field of a partly buried shooter is
/// ([`crate::Shooter::with_dark_parts`]: a floor patch with a box standing on part of it),
/// when its receivers are taken one by one (grouped receivers keep
/// [`HemicubeParams::near_field_radii`]). Its light leaves from beside the box, and its
/// z-buffer, drawn from points there, reads receivers a few radii away 0.6–0.8% too dark even
/// split into 64 eyes; rays to the whole polygon read them right. Such shooters are few (those
/// along a box's footprint), so the rays cost little. On the Cornell box lit by its floor alone
/// (`tests/data/cornell_floor_glow`), the two block faces that take their light from the floor
/// round the other block read −0.79% and −0.63% against Mitsuba with several eyes alone,
/// −0.42% and −0.23% with these rays too, for about 15% more solve time there and none
/// measurable on the default bakes (docs/performance.md).
pub(super) const DARK_NEAR_FIELD: f32 = 2.5;

/// With [`HemicubeParams::reciprocity`], receivers nearer the shooter's centre than this many
/// shooter radii take the exact value instead: the classic hemicube sees from the centre only,
/// which misjudges the form factor from the whole shooter to a receiver close by.
pub(super) const RECIPROCITY_FAR_RADII: f32 = 5.0;

/// For grouped receivers ([`crate::GroupLinks`]), whose shots are the weakest of a solve: with
/// [`HemicubeParams::reciprocity`], a group lying wholly beyond this many shooter radii is
/// trusted with its elements' visibility (shown whole, all of them see the shooter; no pixel
/// centre in it, none does). Nearer groups look each element up, or cast rays within the near
/// field (`docs/performance.md#design-notes-radiosity-formfactor`).
pub(super) const GROUP_FAR_RADII: f32 = 2.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_resolutions_are_refused() {
        for resolution in [7, 0] {
            let params = HemicubeParams {
                resolution,
                ..Default::default()
            };
            assert!(params.validate().is_err(), "{resolution}");
        }
        HemicubeParams::default().validate().unwrap();
    }
}
