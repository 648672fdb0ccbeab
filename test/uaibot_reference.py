"""UAIBot's own runs of the notes' Examples 1, 2 and 3 (000), as the notes write them.

The loops are the notes' code with two changes only: kinematics in UAIBot's float64
Python mode (`mode='python'`; its default C++ mode is float32), and no Simulation object
(nothing is drawn; Example 3's ball, drawn only, is left out). The joint positions of
every cycle are returned.
"""

from __future__ import annotations

import numpy as np
import uaibot as ub

DT = 0.01


def saturated_F(r: np.matrix, A: float = 0.25, w_tol: float = 0.01) -> np.matrix:
    """The notes' fun_F with A = 0.25, w_tol = 0.01 for every component."""
    F = np.matrix(np.zeros(r.shape))
    for i in range(r.shape[0]):
        if abs(r[i, 0]) < w_tol:
            F[i, 0] = -A * (r[i, 0] / w_tol)
        elif r[i, 0] >= w_tol:
            F[i, 0] = -A
        else:
            F[i, 0] = A
    return F


def linear_F(r: np.matrix, K: float = 2.0) -> np.matrix:
    return -K * r


def example_1(fun_F, tmax: float = 6.0) -> np.ndarray:
    """KR5 to trn([-0.3, 0.2, -0.3]) * its start pose; returns q_k, shape (K + 1, 6)."""
    robot = ub.Robot.create_kuka_kr5()
    htm_d = ub.Utils.trn([-0.3, 0.2, -0.3]) * robot.fkm(mode="python")
    x_d, y_d, z_d, s_d = htm_d[0:3, 0], htm_d[0:3, 1], htm_d[0:3, 2], htm_d[0:3, 3]
    n = np.shape(robot.q)[0]
    t = 0.0
    history = [np.array(robot.q).ravel()]
    for _ in range(round(tmax / DT)):
        q = robot.q
        Jg, fk = robot.jac_geo(q, mode="python")
        x_e, y_e, z_e, s_e = fk[0:3, 0], fk[0:3, 1], fk[0:3, 2], fk[0:3, 3]
        r = np.matrix(np.zeros((6, 1)))
        r[0:3] = s_e - s_d
        r[3] = 1 - x_d.T * x_e
        r[4] = 1 - y_d.T * y_e
        r[5] = 1 - z_d.T * z_e
        Jr = np.matrix(np.zeros((6, n)))
        Jr[0:3, :] = Jg[0:3, :]
        Jr[3, :] = x_d.T * ub.Utils.S(x_e) * Jg[3:6, :]
        Jr[4, :] = y_d.T * ub.Utils.S(y_e) * Jg[3:6, :]
        Jr[5, :] = z_d.T * ub.Utils.S(z_e) * Jg[3:6, :]
        u = ub.Utils.dp_inv(Jr, 0.001) * fun_F(r)
        robot.add_ani_frame(time=t + DT, q=robot.q + u * DT)
        t += DT
        history.append(np.array(robot.q).ravel())
    return np.array(history)


def example_2(fun_F, tmax: float = 12.0) -> np.ndarray:
    """KR5 tracking the circle with its z axis along world y; returns q_k, shape (K + 1, 6)."""
    robot = ub.Robot.create_kuka_kr5()
    R, y_c, z_c, omega_d = 0.2, 0.6, 0.6, np.pi / 2

    def s_d(tt):
        return np.matrix([R * np.cos(omega_d * tt), y_c, z_c + R * np.sin(omega_d * tt)]).reshape((3, 1))

    def s_d_dot(tt):
        return np.matrix([-R * omega_d * np.sin(omega_d * tt), 0, R * omega_d * np.cos(omega_d * tt)]).reshape((3, 1))

    z_d = np.matrix([0, 1, 0]).reshape((3, 1))
    n = np.shape(robot.q)[0]
    t = 0.0
    history = [np.array(robot.q).ravel()]
    for _ in range(round(tmax / DT)):
        q = robot.q
        Jg, fk = robot.jac_geo(q, mode="python")
        z_e, s_e = fk[0:3, 2], fk[0:3, 3]
        r = np.matrix(np.zeros((4, 1)))
        r[0:3] = s_e - s_d(t)
        r[3] = 1 - z_d.T * z_e
        Jr = np.matrix(np.zeros((4, n)))
        ff = np.block([[-s_d_dot(t)], [0]])
        Jr[0:3, :] = Jg[0:3, :]
        Jr[3, :] = z_d.T * ub.Utils.S(z_e) * Jg[3:6, :]
        u = ub.Utils.dp_inv(Jr, 0.001) * (fun_F(r) - ff)
        robot.add_ani_frame(time=t + DT, q=robot.q + u * DT)
        t += DT
        history.append(np.array(robot.q).ravel())
    return np.array(history)


def example_3(fun_F, tmax: float = 12.0) -> np.ndarray:
    """Darwin Mini's two arms carrying the ball round a circle; returns q_k = [q_E; q_D], shape (K + 1, 6).

    The notes' loop: the course's right_arm (D) is uaibot's list_of_objects[0], its left_arm (E)
    list_of_objects[1]; each arm is stepped with its own add_ani_frame. The ball, drawn only,
    is left out.
    """
    robot = ub.Robot.create_darwin_mini()
    right_arm = robot.list_of_objects[0]
    left_arm = robot.list_of_objects[1]
    t = 0.0

    def set_configuration_speed(arm, qdot_des):
        arm.add_ani_frame(time=t + DT, q=arm.q + qdot_des * DT)

    right_arm.add_ani_frame(0, q=[0.50289982, -0.12686379, -0.0784082])
    left_arm.add_ani_frame(0, q=[2.63894549, -0.12686379, -0.0784082])
    radius_mov, omega_mov = 0.05, 2 * np.pi / 3

    def s_bd(tt):
        return np.matrix(
            [0.35, radius_mov * np.cos(omega_mov * tt), 0.6 + radius_mov * np.sin(omega_mov * tt)]
        ).reshape((3, 1))

    def dot_s_bd(tt):
        return np.matrix(
            [0, -omega_mov * radius_mov * np.sin(omega_mov * tt), omega_mov * radius_mov * np.cos(omega_mov * tt)]
        ).reshape((3, 1))

    s_ED0 = left_arm.fkm(mode="python")[0:3, 3] - right_arm.fkm(mode="python")[0:3, 3]
    history = [np.concatenate([np.array(left_arm.q).ravel(), np.array(right_arm.q).ravel()])]
    for _ in range(round(tmax / DT)):
        q_E = left_arm.q
        q_D = right_arm.q
        Jg_E, fk_E = left_arm.jac_geo(q_E, mode="python")
        Jg_D, fk_D = right_arm.jac_geo(q_D, mode="python")
        s_E = fk_E[0:3, 3]
        s_D = fk_D[0:3, 3]
        r = np.matrix(np.zeros((6, 1)))
        r[0:3, 0] = s_E - s_D - s_ED0
        r[3:6, 0] = (s_E + s_D) / 2 - s_bd(t)
        Jr = np.matrix(np.zeros((6, 6)))
        Jr[0:3, 0:3] = Jg_E[0:3, :]
        Jr[0:3, 3:6] = -Jg_D[0:3, :]
        Jr[3:6, 0:3] = Jg_E[0:3, :] / 2
        Jr[3:6, 3:6] = Jg_D[0:3, :] / 2
        ff = np.matrix(np.zeros((6, 1)))
        ff[3:6, 0] = -dot_s_bd(t)
        u = ub.Utils.dp_inv(Jr, 0.001) * (fun_F(r) - ff)
        set_configuration_speed(left_arm, u[0:3, 0])
        set_configuration_speed(right_arm, u[3:6, 0])
        t += DT
        history.append(np.concatenate([np.array(left_arm.q).ravel(), np.array(right_arm.q).ravel()]))
    return np.array(history)
