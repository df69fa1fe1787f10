//! The polygon formulas the radiosity crates share, written once for both precisions: Newell's
//! vector (a polygon's normal and twice its area), triangle and fan areas, area centroids, and
//! the Rec. 709 luminance weights; and a union-find over ids.
//!
//! Every formula is generic over [`Vector`], which glam's [`Vec3`] (f32) and [`DVec3`] (f64)
//! implement with glam's own operations, so a call computes exactly what the same expression
//! written on that type would, bit for bit. Where two callers need different arithmetic for
//! the "same" quantity, there are two functions, and their docs say how they differ.
//!
//! ```
//! use glam::DVec3;
//! let square = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
//! let n = radiosity_geom::newell(square);
//! assert_eq!((n.normalize(), 0.5 * n.length()), (DVec3::Z, 1.0));
//! assert_eq!(radiosity_geom::area_centroid(square.into_iter()), DVec3::new(0.5, 0.5, 0.0));
//! ```
#![deny(missing_docs)]

mod color;
mod polygon;
mod union_find;

pub use color::{LUMINANCE, luminance};
pub use polygon::{area_centroid, clip_convex, fan_areas, newell, planar_centroid, triangle_area};
pub use union_find::UnionFind;

use std::ops::{Add, AddAssign, Div, Mul, Sub};

use glam::{DVec3, Vec3};

/// A component type of a [`Vector`]: f32 or f64.
pub trait Scalar:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + AddAssign
    + Mul<Output = Self>
    + Div<Output = Self>
    + sealed::Sealed
{
    /// 0.
    const ZERO: Self;
    /// 1/2, the factor from a cross product's length to a triangle's area.
    const HALF: Self;
    /// 3, the divisor of a triangle's vertex sum for its centroid.
    const THREE: Self;
    /// A count of points in this precision (`n as f32` or `n as f64`).
    fn from_count(n: usize) -> Self;
}

/// A 3-vector in either precision: [`Vec3`] or [`DVec3`]. Sealed; the formulas of this crate
/// are written against it.
pub trait Vector:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + AddAssign
    + Mul<Self::Scalar, Output = Self>
    + Div<Self::Scalar, Output = Self>
    + std::iter::Sum
    + sealed::Sealed
{
    /// The component type.
    type Scalar: Scalar + Mul<Self, Output = Self>;
    /// The zero vector.
    const ZERO: Self;
    /// glam's cross product.
    fn cross(self, rhs: Self) -> Self;
    /// glam's dot product.
    fn dot(self, rhs: Self) -> Self::Scalar;
    /// glam's length.
    fn length(self) -> Self::Scalar;
    /// This precision's vector nearest to `v` (each component `as f32` for [`Vec3`]).
    fn from_dvec3(v: DVec3) -> Self;
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
    impl Sealed for glam::Vec3 {}
    impl Sealed for glam::DVec3 {}
}

macro_rules! impl_precision {
    ($vector:ty, $scalar:ty, $from_dvec3:expr) => {
        impl Scalar for $scalar {
            const ZERO: Self = 0.0;
            const HALF: Self = 0.5;
            const THREE: Self = 3.0;
            #[inline]
            fn from_count(n: usize) -> Self {
                n as $scalar
            }
        }

        impl Vector for $vector {
            type Scalar = $scalar;
            const ZERO: Self = <$vector>::ZERO;
            #[inline]
            fn cross(self, rhs: Self) -> Self {
                <$vector>::cross(self, rhs)
            }
            #[inline]
            fn dot(self, rhs: Self) -> $scalar {
                <$vector>::dot(self, rhs)
            }
            #[inline]
            fn length(self) -> $scalar {
                <$vector>::length(self)
            }
            #[inline]
            fn from_dvec3(v: DVec3) -> Self {
                $from_dvec3(v)
            }
        }
    };
}

impl_precision!(Vec3, f32, DVec3::as_vec3);
impl_precision!(DVec3, f64, std::convert::identity);
