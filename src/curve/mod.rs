//! Axial curves: B-spline geometry in f64.

pub mod bspline;

pub use bspline::{BSpline, CurveDefectKind, CurvePoint, MAX_DEGREE};
