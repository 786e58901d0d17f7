"""A CBF safety filter in your own loop: ricl.make("cbf-unicycle") + step().

A robot drives straight at a walking human; the filter bends its command around the human's
zone.  The "world" is the unicycle kinematics (4.1) integrated with Euler steps.
"""

import numpy as np

import ricl
from ricl.ocp.proxemics import Human


def main(dt: float = 0.01, duration: float = 20.0) -> float:
    human = Human.make(center=[2.0, 0.05], velocity=[-0.02, 0.0], radius=0.45)
    filt = ricl.make("cbf-unicycle", humans=[human], v_max=0.3, omega_max=0.5, lookahead=0.1, gamma=1.0)
    pose, closest = np.array([0.0, 0.0, 0.0]), np.inf
    for k in range(int(round(duration / dt))):
        t = k * dt
        goal = np.array([4.0, 0.0])                                       # the nominal: head for the goal
        heading = np.arctan2(*(goal - pose[:2])[::-1]) - pose[2]
        speed = min(0.3, 0.5 * np.linalg.norm(goal - pose[:2]))
        z_nom = np.array([speed, 2.0 * np.arctan2(np.sin(heading), np.cos(heading))])
        v, w = filt.step(t, pose, z_nom)                                  # the filtered command
        pose = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), w])
        closest = min(closest, np.linalg.norm(pose[:2] - human.position(t + dt)) - human.radius)
    print(f"final position {pose[:2].round(3)}, closest approach to the zone {closest:.3f} m (>= 0: never inside)")
    return closest


if __name__ == "__main__":
    assert main() >= 0.0
