//! Axial curves: B-spline geometry in f64, and the constrained change of control points that
//! LCF handles solve for.

pub mod bspline;
pub mod closest;
pub mod constrained;

pub use bspline::{BSpline, CurveDefectKind, CurvePoint, MAX_DEGREE};
