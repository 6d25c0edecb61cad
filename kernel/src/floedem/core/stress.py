"""Principal stresses of the kernel's averaged stress tensors (eq. 8), named by role.

Principal stresses come from the symmetric part of the averaged tensor (the tangential part
is not symmetric). They are named by role (docs/model.md, section 5): ``sigma_c`` acts along
the axis of the constant strain rate e_c, ``sigma_v`` along the axis of the variable rate
e_v; ``orientation`` "x" puts e_c on x, "y" on y. The deviatoric principal stress is
``sigma_dev = (sigma_c - sigma_v) / 2``; its normal and tangential parts project the
symmetric part of each partial tensor on the principal axes of the total tensor, so
``sigma_dev_normal + sigma_dev_tangential == sigma_dev`` exactly.
"""

from __future__ import annotations

import numpy as np


def symmetric_part(tensor) -> np.ndarray:
    """(T + T^T) / 2 of a stack of 2x2 tensors (..., 2, 2)."""
    t = np.asarray(tensor, dtype=float)
    return 0.5 * (t + np.swapaxes(t, -1, -2))


def principal_stresses(tensor):
    """Principal stresses of the symmetric part of 2x2 tensors (..., 2, 2).

    Returns ``(s1, s2, theta)``: s1 >= s2, and theta in degrees, in (-90, 90], the angle of
    s1's direction from the x axis (counter-clockwise positive).
    """
    s = symmetric_part(tensor)
    sxx, syy, sxy = s[..., 0, 0], s[..., 1, 1], s[..., 0, 1]
    mean = 0.5 * (sxx + syy)
    half = 0.5 * (sxx - syy)
    radius = np.hypot(half, sxy)
    theta = 0.5 * np.degrees(np.arctan2(sxy, half))
    return mean + radius, mean - radius, theta


def principal_axes(tensor):
    """Principal stresses named by the coordinate axis nearer to their direction.

    Returns ``(sigma_x, sigma_y, angle)``: the principal stress whose direction is closer to
    x, the one closer to y, and the rotation of the principal axes from the x/y axes in
    degrees, in [-45, 45] (counter-clockwise positive).
    """
    s1, s2, theta = principal_stresses(tensor)
    major_on_x = np.abs(theta) <= 45.0
    sigma_x = np.where(major_on_x, s1, s2)
    sigma_y = np.where(major_on_x, s2, s1)
    angle = np.where(major_on_x, theta, theta - 90.0 * np.sign(theta))
    return sigma_x, sigma_y, angle


def project_on_axes(tensor, angle):
    """Normal stresses d^T S d of the symmetric part S on the axes rotated by ``angle``
    (degrees) from x/y: d_x = (cos a, sin a), d_y = (-sin a, cos a)."""
    s = symmetric_part(tensor)
    a = np.radians(np.asarray(angle, dtype=float))
    c, sn = np.cos(a), np.sin(a)
    sxx, syy, sxy = s[..., 0, 0], s[..., 1, 1], s[..., 0, 1]
    on_x = c * c * sxx + 2 * c * sn * sxy + sn * sn * syy
    on_y = sn * sn * sxx - 2 * c * sn * sxy + c * c * syy
    return on_x, on_y


def check_orientation(orientation) -> str:
    """The orientation "x" or "y", refused otherwise."""
    o = str(orientation)
    if o not in ("x", "y"):
        raise ValueError(f"orientation must be 'x' or 'y', got {orientation!r}")
    return o


def role_stresses(stress, orientation, stress_normal=None, stress_tangential=None) -> dict:
    """Principal stresses by role of tensors (..., 2, 2).

    Returns a dict of arrays: ``sigma_c``, ``sigma_v``, ``angle`` (degrees, principal axes
    from x/y) and ``sigma_dev`` = (sigma_c - sigma_v)/2; with the partial tensors also
    ``sigma_c_normal``, ``sigma_v_normal``, ``sigma_dev_normal`` and the same for
    ``tangential``, on the principal axes of the total tensor (so the parts add up).
    """
    o = check_orientation(orientation)
    sigma_x, sigma_y, angle = principal_axes(stress)
    out = {"angle": angle}

    def by_role(on_x, on_y):
        return (on_x, on_y) if o == "x" else (on_y, on_x)

    out["sigma_c"], out["sigma_v"] = by_role(sigma_x, sigma_y)
    out["sigma_dev"] = 0.5 * (out["sigma_c"] - out["sigma_v"])
    for name, part in (("normal", stress_normal), ("tangential", stress_tangential)):
        if part is None:
            continue
        c, v = by_role(*project_on_axes(part, angle))
        out[f"sigma_c_{name}"], out[f"sigma_v_{name}"] = c, v
        out[f"sigma_dev_{name}"] = 0.5 * (c - v)
    return out
