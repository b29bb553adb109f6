"""Where a Blender curve becomes a rig curve (docs/blender.md): the curve object's one spline,
mapped exactly or refused with the reason.

- POLY: degree 1, the points as control points (a polyline is the degree-1 B-spline through them).
- NURBS with every weight 1, `use_endpoint_u` on and `use_bezier_u` off: degree `order_u − 1`, open,
  the clamped uniform knots axdeform uses.
- NURBS with `use_cyclic_u`: closed, the uniform periodic B-spline axdeform uses.

Anything else — Bézier splines, weights other than 1, several splines, NURBS without endpoint
knots — cannot be the same curve in axdeform, so it is refused rather than approximated. Points
are in world space (the curve object's matrix applied).
"""

import numpy as np


class CurveRefused(ValueError):
    """The curve cannot be mapped exactly; the message says why."""


def spline_of(curve_obj):
    """The curve object's one spline, or why not."""
    if curve_obj is None or curve_obj.type != "CURVE":
        raise CurveRefused(f"{getattr(curve_obj, 'name', 'nothing')!r} is not a curve object")
    splines = curve_obj.data.splines
    if len(splines) != 1:
        raise CurveRefused(f"curve {curve_obj.name!r} has {len(splines)} splines; axdeform binds to one")
    return splines[0]


def spline_shape(spline):
    """(degree, closed) of a spline axdeform represents exactly, or why not."""
    if spline.type == "POLY":
        return 1, bool(spline.use_cyclic_u)
    if spline.type != "NURBS":
        raise CurveRefused(f"a {spline.type} spline cannot be an axdeform curve exactly: use NURBS or Poly")
    weights = np.array([p.co[3] for p in spline.points])
    if np.any(np.abs(weights - 1.0) > 1e-9):
        raise CurveRefused("NURBS weights other than 1 are rational curves; axdeform's are polynomial B-splines")
    if spline.use_bezier_u:
        raise CurveRefused("a NURBS spline with Bezier knots is not axdeform's clamped uniform B-spline: turn Bezier off")
    degree = spline.order_u - 1
    if spline.use_cyclic_u:
        return degree, True
    if not spline.use_endpoint_u:
        raise CurveRefused("an open NURBS spline needs Endpoint on (axdeform's open curves meet their end points)")
    return degree, False


def world_points(curve_obj, spline, matrix=None):
    """The spline's control points in world space, (m, 3) float64."""
    m = np.array(matrix if matrix is not None else curve_obj.matrix_world, dtype=np.float64)
    if spline.type in {"POLY", "NURBS"}:
        local = np.array([p.co[:3] for p in spline.points], dtype=np.float64)
    else:
        raise CurveRefused(f"a {spline.type} spline has no control points axdeform reads")
    return local @ m[:3, :3].T + m[:3, 3]


def rig_curve(curve_obj, name=None):
    """The rig curve (a dict as the rig file writes it) of the curve object as it stands."""
    spline = spline_of(curve_obj)
    degree, closed = spline_shape(spline)
    points = world_points(curve_obj, spline)
    need = degree + 1 if not closed else degree + 1
    if len(points) < need:
        raise CurveRefused(f"a degree-{degree} curve needs at least {need} points; {curve_obj.name!r} has {len(points)}")
    return {
        "name": name or curve_obj.name,
        "degree": int(degree),
        "closed": closed,
        "control_points": points.tolist(),
    }
