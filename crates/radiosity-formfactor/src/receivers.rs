//! The points that receive a shot, as slices of the caller's arrays, and how they map to elements.

use glam::Vec3;

use crate::error::check_length;
use crate::{Error, NO_ELEMENT, Result};

/// Which element (or elements) each receiver point stands for: the hemicube computes one value
/// per element and needs this link; the point methods ignore it.
#[derive(Clone, Copy, Debug)]
pub enum ReceiverLinks<'a> {
    /// Receiver `j` is element `j`'s centre: `points.len() == element_areas.len()`.
    Centres,
    /// Receiver `j` is a mesh vertex shared by the elements
    /// `elements[offsets[j]..offsets[j + 1]]` (compressed rows, `offsets.len() == n + 1`).
    Vertices {
        /// Row starts into `elements`, one more than there are receivers.
        offsets: &'a [u32],
        /// Element ids adjacent to each vertex, row after row.
        elements: &'a [u32],
    },
    /// Receiver `j` is element `j`'s centre, and the elements gather into groups (a solver's
    /// patches) that the hemicube draws instead of the elements: the cheapest shots, for the
    /// weakest shooters, whose light is smooth at the groups' scale (see [`GroupLinks`]).
    Groups(GroupLinks<'a>),
}

/// Elements gathered into groups for the hemicube, with the groups' own surfaces to draw: a
/// few hundred patches instead of ten thousand elements make a shot several times cheaper.
/// Visibility is then decided per group (a group wholly shown or wholly hidden stands for
/// its elements), and per element only in a group partly hidden (a z-buffer lookup at the
/// element's centre). Each visible element takes its exact value: the pixels say only what is
/// shown, as for receivers one by one. The point methods ignore the grouping.
#[derive(Clone, Copy, Debug)]
pub struct GroupLinks<'a> {
    /// Per receiver (element): its group, below the number of groups
    /// (`member_offsets.len() - 1`).
    pub element_groups: &'a [u32],
    /// The receivers of each group in compressed rows: group `k`'s are
    /// `members[member_offsets[k]..member_offsets[k + 1]]` (one offset more than there are
    /// groups, rising from 0 to `members.len()`), each receiver in the row of its group in
    /// `element_groups`.
    /// A grouped hemicube shot goes row by row: a receiver in no row gets nothing.
    pub member_offsets: &'a [u32],
    /// Receiver indices, group after group.
    pub members: &'a [u32],
    /// The groups' surfaces as triangles (world space).
    pub triangles: &'a [[Vec3; 3]],
    /// Per triangle: its group (or [`NO_ELEMENT`] for an occluder that receives nothing).
    pub triangle_groups: &'a [u32],
    /// Per triangle: whether another triangle lies back to back with it (see
    /// [`crate::VisibilityBuilder::back_to_back`]).
    pub back_to_back: &'a [bool],
}

impl GroupLinks<'_> {
    /// The number of groups: one fewer than the member offsets (0 for none).
    pub fn n_groups(&self) -> usize {
        self.member_offsets.len().saturating_sub(1)
    }

    /// Lengths and group ids for `n` receivers: what a shot needs to index safely.
    pub(crate) fn check_shape(&self, n: usize) -> Result<()> {
        check_length("receiver groups", n, self.element_groups.len())?;
        let m = self.triangles.len();
        if self.triangle_groups.len() != m || self.back_to_back.len() != m {
            return Err(Error::LengthMismatch {
                what: "group triangle tags and back-to-back flags",
                expected: m,
                actual: self.triangle_groups.len().min(self.back_to_back.len()),
            });
        }
        let n_groups = self.n_groups();
        let offsets = self.member_offsets;
        if offsets.first() != Some(&0)
            || offsets.windows(2).any(|w| w[0] > w[1])
            || offsets
                .last()
                .is_some_and(|&o| o as usize != self.members.len())
        {
            return Err(Error::BadLinks {
                reason: "group member offsets must rise from 0 to members.len()",
            });
        }
        if let Some(&e) = self
            .element_groups
            .iter()
            .chain(self.triangle_groups.iter().filter(|&&t| t != NO_ELEMENT))
            .find(|&&e| e as usize >= n_groups)
        {
            return Err(Error::ElementOutOfRange {
                element: e,
                n_elements: n_groups,
            });
        }
        Ok(())
    }
}

/// The points that receive a shot: positions, unit normals (the receiving side), and the areas of
/// the elements the [`crate::Visibility`] triangles are tagged with.
///
/// Receivers may be element centres ([`Receivers::at_element_centres`]) or element vertices
/// ([`Receivers::at_vertices`]); centres are the more accurate (see the crate documentation).
#[derive(Clone, Copy, Debug)]
pub struct Receivers<'a> {
    /// Receiver positions.
    pub points: &'a [Vec3],
    /// Unit normals; a receiver gathers only from the half-space its normal points to.
    pub normals: &'a [Vec3],
    /// Area of every element, indexed by the element id of the visibility triangles.
    pub element_areas: &'a [f32],
    /// How receivers map to elements.
    pub links: ReceiverLinks<'a>,
}

impl<'a> Receivers<'a> {
    /// Receivers at element centres: receiver `j` is element `j`.
    pub fn at_element_centres(
        centres: &'a [Vec3],
        normals: &'a [Vec3],
        element_areas: &'a [f32],
    ) -> Self {
        Self {
            points: centres,
            normals,
            element_areas,
            links: ReceiverLinks::Centres,
        }
    }

    /// Receivers at mesh vertices, with the elements around each vertex in compressed rows.
    pub fn at_vertices(
        points: &'a [Vec3],
        normals: &'a [Vec3],
        element_areas: &'a [f32],
        offsets: &'a [u32],
        elements: &'a [u32],
    ) -> Self {
        Self {
            points,
            normals,
            element_areas,
            links: ReceiverLinks::Vertices { offsets, elements },
        }
    }

    /// Receivers at element centres, drawn by the hemicube as the groups of `groups`.
    pub fn at_element_centres_in_groups(
        centres: &'a [Vec3],
        normals: &'a [Vec3],
        element_areas: &'a [f32],
        groups: GroupLinks<'a>,
    ) -> Self {
        Self {
            points: centres,
            normals,
            element_areas,
            links: ReceiverLinks::Groups(groups),
        }
    }

    /// The groups the hemicube draws instead of the elements, if the receivers have them.
    pub(crate) fn groups(&self) -> Option<&GroupLinks<'a>> {
        match &self.links {
            ReceiverLinks::Groups(g) => Some(g),
            _ => None,
        }
    }

    /// Number of receivers.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no receivers.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Checks that the slices agree in length, normals are unit, areas positive and links in range.
    pub fn validate(&self) -> Result<()> {
        let n = self.points.len();
        check_length("receiver normals", n, self.normals.len())?;
        for (j, (p, nrm)) in self.points.iter().zip(self.normals).enumerate() {
            if !p.is_finite() {
                return Err(Error::NonFinite {
                    what: "receiver point",
                    index: j,
                });
            }
            if nrm.is_nan() || (nrm.length_squared() - 1.0).abs() >= 1e-3 {
                return Err(Error::NotUnitNormal {
                    index: j,
                    length: nrm.length(),
                });
            }
        }
        for (e, a) in self.element_areas.iter().enumerate() {
            if !(*a > 0.0 && a.is_finite()) {
                return Err(Error::BadElementArea {
                    element: e,
                    area: *a,
                });
            }
        }
        let n_elements = self.element_areas.len();
        match self.links {
            ReceiverLinks::Centres => check_one_element_each(n, n_elements),
            ReceiverLinks::Vertices { offsets, elements } => {
                check_vertex_links(n, n_elements, offsets, elements)
            }
            ReceiverLinks::Groups(g) => {
                check_one_element_each(n, n_elements)?;
                g.validate(n)
            }
        }
    }
}

/// Receivers at element centres: one element per receiver.
fn check_one_element_each(n: usize, n_elements: usize) -> Result<()> {
    check_length("element areas (receivers at centres)", n, n_elements)?;
    Ok(())
}

/// Receivers at vertices: `n + 1` offsets rising to `elements.len()`, element ids in range.
fn check_vertex_links(
    n: usize,
    n_elements: usize,
    offsets: &[u32],
    elements: &[u32],
) -> Result<()> {
    check_length("vertex link offsets", n + 1, offsets.len())?;
    if offsets.windows(2).any(|w| w[0] > w[1])
        || offsets
            .last()
            .is_some_and(|&o| o as usize != elements.len())
    {
        return Err(Error::BadLinks {
            reason: "offsets must rise to elements.len()",
        });
    }
    if let Some(&e) = elements.iter().find(|&&e| e as usize >= n_elements) {
        return Err(Error::ElementOutOfRange {
            element: e,
            n_elements,
        });
    }
    Ok(())
}

impl GroupLinks<'_> {
    /// Everything of [`GroupLinks::check_shape`], plus each group's members being its
    /// receivers, every receiver in one row, and finite triangles.
    fn validate(&self, n: usize) -> Result<()> {
        self.check_shape(n)?;
        // (`check_shape` checked the offsets.)
        if self.members.len() != n {
            return Err(Error::BadLinks {
                reason: "every receiver must be a member of one group",
            });
        }
        for k in 0..self.n_groups() {
            let row = self.member_offsets[k] as usize..self.member_offsets[k + 1] as usize;
            if self.members[row]
                .iter()
                .any(|&j| self.element_groups.get(j as usize) != Some(&(k as u32)))
            {
                return Err(Error::BadLinks {
                    reason: "a group's members must be the receivers of that group",
                });
            }
        }
        if let Some(k) = self
            .triangles
            .iter()
            .position(|t| !t.iter().all(|v| v.is_finite()))
        {
            return Err(Error::NonFinite {
                what: "group triangle",
                index: k,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouped_receivers_validate_their_links() {
        let p = [Vec3::ZERO; 3];
        let n = [Vec3::Z; 3];
        let a = [1.0; 3];
        let tri = [[Vec3::ZERO, Vec3::X, Vec3::Y]];
        let links =
            |groups: &'static [u32], offsets: &'static [u32], members: &'static [u32]| GroupLinks {
                element_groups: groups,
                member_offsets: offsets,
                members,
                triangles: &tri,
                triangle_groups: &[0],
                back_to_back: &[false],
            };
        let ok = links(&[0, 0, 1], &[0, 2, 3], &[0, 1, 2]);
        Receivers::at_element_centres_in_groups(&p, &n, &a, ok)
            .validate()
            .unwrap();
        for bad in [
            links(&[0, 0, 1], &[0, 1, 3], &[0, 1, 2]), // receiver 1 in group 1's row
            links(&[0, 0, 1], &[0, 2], &[0, 1, 2]),    // one offset short
            links(&[0, 0, 1], &[0, 3, 2], &[0, 1, 2]), // offsets falling
            links(&[0, 0, 1], &[1, 2, 3], &[0, 1, 2]), // offsets not from 0
            links(&[0, 0, 1], &[0, 2, 3], &[0, 1]),    // a receiver in no row
        ] {
            assert!(matches!(
                Receivers::at_element_centres_in_groups(&p, &n, &a, bad).validate(),
                Err(Error::BadLinks { .. })
            ));
        }
        assert!(matches!(
            Receivers::at_element_centres_in_groups(
                &p,
                &n,
                &a,
                links(&[0, 0, 2], &[0, 2, 3], &[0, 1, 2])
            )
            .validate(),
            Err(Error::ElementOutOfRange { element: 2, .. })
        ));
    }

    #[test]
    fn receivers_validate_lengths_and_links() {
        let p = [Vec3::ZERO; 2];
        let n = [Vec3::Z; 2];
        let a = [1.0; 2];
        Receivers::at_element_centres(&p, &n, &a)
            .validate()
            .unwrap();
        assert!(
            Receivers::at_element_centres(&p, &n[..1], &a)
                .validate()
                .is_err()
        );
        let off = [0, 1, 3];
        Receivers::at_vertices(&p, &n, &a, &off, &[0, 0, 1])
            .validate()
            .unwrap();
        assert!(matches!(
            Receivers::at_vertices(&p, &n, &a, &off, &[0, 0, 5]).validate(),
            Err(Error::ElementOutOfRange {
                element: 5,
                n_elements: 2
            })
        ));
    }
}
