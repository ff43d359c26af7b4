"""imubench's conventions as code, standard library only (docs/score.md, "Conventions").

- The accelerometer reads the gravity direction in g (+1 g along an axis pointing down,
  thesis Eq. 2.1): minus the specific force of EuRoC, Kalibr and ROS.
- A pose is (phi, psi, theta): axis u = (cos phi cos psi, cos phi sin psi, sin phi) in W,
  R_WA = Rot(u, theta), gravity in A = R_WA^T e_z.
- Quaternions [w, x, y, z], Hamilton; misalignment_quat is R_SA (A -> S).
"""
import math


def rotate_back(q, v):
    """R^T v for the unit quaternion q = [w, x, y, z] (S -> A for q = R_SA)."""
    w, x, y, z = q
    # R^T is the rotation of the conjugate quaternion.
    x, y, z = -x, -y, -z
    tx = 2.0 * (y * v[2] - z * v[1])
    ty = 2.0 * (z * v[0] - x * v[2])
    tz = 2.0 * (x * v[1] - y * v[0])
    return [
        v[0] + w * tx + (y * tz - z * ty),
        v[1] + w * ty + (z * tx - x * tz),
        v[2] + w * tz + (x * ty - y * tx),
    ]


def pose_from_gravity(g, psi_deg):
    """(phi_deg, theta_deg) of the pose whose gravity in A is along g, psi as commanded.

    With c = cos psi, s = sin psi and g normalised:
      tan phi = (c g_x + s g_y) / (1 - g_z),
      theta = atan2(cos phi (-s g_x + c g_y), g_z - sin^2 phi).
    None where g is along +z_A (theta = 0 or phi = +-90: not determined).
    """
    n = math.sqrt(sum(a * a for a in g))
    if n == 0.0:
        return None
    gx, gy, gz = (a / n for a in g)
    c, s = math.cos(math.radians(psi_deg)), math.sin(math.radians(psi_deg))
    if 1.0 - gz < 1e-12:
        return None
    phi = math.atan2(c * gx + s * gy, 1.0 - gz)
    theta = math.atan2(math.cos(phi) * (-s * gx + c * gy), gz - math.sin(phi) ** 2)
    return math.degrees(phi), math.degrees(theta)


def gravity_of_pose(phi_deg, psi_deg, theta_deg):
    """Gravity in A of the pose (phi, psi, theta): R_WA^T e_z (Rodrigues)."""
    p, s, t = (math.radians(a) for a in (phi_deg, psi_deg, theta_deg))
    u = (math.cos(p) * math.cos(s), math.cos(p) * math.sin(s), math.sin(p))
    ct, st = math.cos(t), math.sin(t)
    # Rot(u, -theta) e_z = e_z cos t - (u x e_z) sin t + u u_z (1 - cos t).
    uxe = (u[1], -u[0], 0.0)
    return [(i == 2) * ct - uxe[i] * st + u[i] * u[2] * (1.0 - ct) for i in range(3)]
