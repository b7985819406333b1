"""The Dormand-Prince 8(5,3) Runge-Kutta method (DOP853): its tableau, its
7th-order continuous extension and its step-size control, vendored here so
that the vectorised integrator (:mod:`cvtsim.solvers.events_driver`) depends
on no private module.

The coefficients are those of Hairer, Norsett and Wanner, *Solving Ordinary
Differential Equations I: Nonstiff Problems*, 2nd ed., Springer 1993,
section II.10 (the code DOP853), as scipy.integrate's DOP853 carries them
(tests/test_dop853.py checks that they equal scipy's, where scipy's
private module can be imported). The step controller is the standard one of
section II.4 (eq 4.13) with the safety factor and the limits of the step
change that scipy's explicit Runge-Kutta solvers use.
"""

import numpy as np

N_STAGES = 12
N_STAGES_EXTENDED = 16
INTERPOLATOR_POWER = 7

#: Nodes c_i.
C = np.array([
    0.0,
    0.05260015195876773,
    0.0789002279381516,
    0.1183503419072274,
    0.2816496580927726,
    0.3333333333333333,
    0.25,
    0.3076923076923077,
    0.6512820512820513,
    0.6,
    0.8571428571428571,
    1.0,
    1.0,
    0.1,
    0.2,
    0.7777777777777778,
])

#: The Runge-Kutta matrix a_ij, the extra stages of the continuous extension
#: in its rows N_STAGES + 1 and on.
A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259, 0.0, 0.0, 0.0, 0.0],
    [0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025, -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699, -0.008298, 0.0, 0.0, 0.0],
    [0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566, -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584, -0.00034046500868740456, 0.1413124436746325, 0.0, 0.0],
    [-0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599, 4.06898981839711, 0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145, 2.9475147891527724, -9.15095847217987, 0.0],
])

#: Weights of the 8th-order solution.
B = np.array([
    0.054293734116568765,
    0.0,
    0.0,
    0.0,
    0.0,
    4.450312892752409,
    1.8915178993145003,
    -5.801203960010585,
    0.3111643669578199,
    -0.1521609496625161,
    0.20136540080403034,
    0.04471061572777259,
])

#: The 3rd- and 5th-order error estimators.
E3 = np.array([
    -0.18980075407240762,
    0.0,
    0.0,
    0.0,
    0.0,
    4.450312892752409,
    1.8915178993145003,
    -5.801203960010585,
    -0.4226823213237919,
    -0.1521609496625161,
    0.20136540080403034,
    0.02265179219836082,
    0.0,
])

E5 = np.array([
    0.01312004499419488,
    0.0,
    0.0,
    0.0,
    0.0,
    -1.2251564463762044,
    -0.4957589496572502,
    1.6643771824549864,
    -0.35032884874997366,
    0.3341791187130175,
    0.08192320648511571,
    -0.022355307863886294,
    0.0,
])

#: Coefficients of the continuous extension's higher terms.
D = np.array([
    [-8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917, 2.38466765651207, 2.117034582445028, -0.871391583777973, 2.2404374302607883, 0.6315787787694688, -0.08899033645133331, 18.148505520854727, -9.194632392478356, -4.436036387594894],
    [10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028, -374.5467547226902, -22.113666853125306, 7.733432668472264, -30.674084731089398, -9.332130526430229, 15.697238121770845, -31.139403219565178, -9.35292435884448, 35.81684148639408],
    [19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758, 527.8081592054236, -11.57390253995963, 6.8812326946963, -1.0006050966910838, 0.7777137798053443, -2.778205752353508, -60.19669523126412, 84.32040550667716, 11.99229113618279],
    [-25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455, 357.6391179106141, 93.40532418362432, -37.45832313645163, 104.0996495089623, 29.8402934266605, -43.53345659001114, 96.32455395918828, -39.17726167561544, -149.72683625798564],
])

#: Step-size control: safety factor, least and greatest change of the step in
#: one go, and the exponent -1/(q+1) with q = 7 the order of the estimator.
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0


def step_control(flat, y, y1, hs, rtol, atol):
    """The error of a step of each row, and the factor for its next step
    (scipy's DOP853 estimate and controller): ``flat`` the stages, shape
    (stages + 1, components x rows), components first as ``y`` and ``y1``
    (the states before and after, shape (components, rows)), ``hs`` the
    rows' steps. A step whose estimate or end state is not finite (it
    overflowed) has an infinite error: it is rejected. Returns
    ``(err, factor)``; the step is accepted where ``err < 1``."""
    k = y.shape[1]
    scale = atol + np.maximum(np.abs(y), np.abs(y1)) * rtol
    e5 = (E5 @ flat[:N_STAGES + 1]).reshape(-1, k) / scale
    e3 = (E3 @ flat[:N_STAGES + 1]).reshape(-1, k) / scale
    n5, n3 = (e5 * e5).sum(axis=0), (e3 * e3).sum(axis=0)
    den = n5 + 0.01 * n3
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        err = np.where(den > 0.0, hs * n5 / np.sqrt(den * y.shape[0]), 0.0)
        err[~np.isfinite(den) | ~np.isfinite(y1).all(axis=0)] = np.inf
        factor = np.where(err == 0.0, MAX_FACTOR,
                          np.minimum(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT))
    return err, factor


def accept(flat, y, y1, hs, h, rejected, rtol, atol):
    """Accept or reject each row's step (:func:`step_control`): rejected
    steps are shortened in ``h`` and flagged in ``rejected`` (in place);
    returns the accepted rows' positions and the factor for their next step
    (at most 1 right after a rejection, as scipy's controller)."""
    err, factor = step_control(flat, y, y1, hs, rtol, atol)
    ok = err < 1.0
    if not ok.all():
        bad = ~ok
        with np.errstate(divide="ignore", over="ignore"):
            h[bad] = hs[bad] * np.maximum(MIN_FACTOR, SAFETY * err[bad] ** ERROR_EXPONENT)
        rejected |= bad
    a = np.nonzero(ok)[0]
    grow = np.where(rejected[a], np.minimum(1.0, factor[a]), factor[a])
    rejected[a] = False
    return a, grow


def extra_stages(K, y_old, h, rates):
    """The three extra stages of the continuous extension, into ``K[13:16]``
    (in place): ``K`` the steps' stages, shape (N_STAGES_EXTENDED,
    components, rows), its first N_STAGES + 1 filled (the last the rates at
    the step's end); ``y_old`` the states before the steps (components,
    rows), ``h`` their lengths; ``rates(z, out)`` puts the right-hand side at
    states ``z`` into ``out``."""
    for s, coefficients in enumerate(A[N_STAGES + 1:], start=N_STAGES + 1):
        z = (coefficients[:s] @ K[:s].reshape(s, -1)).reshape(y_old.shape)
        z *= h
        z += y_old
        rates(z, K[s])


def extension(K, y_old, y_new, h):
    """Coefficients of the 7th-order continuous extension (for :func:`dense`)
    of steps of lengths ``h`` from ``y_old`` to ``y_new`` (both (rows,
    components)) with all their stages ``K`` (N_STAGES_EXTENDED, components,
    rows; :func:`extra_stages`): shape (INTERPOLATOR_POWER, rows,
    components)."""
    rows = K.shape[2]
    stages = K.transpose(0, 2, 1)  # (stage, row, component)
    hc = h[:, None]
    dy = y_new - y_old
    F = np.empty((INTERPOLATOR_POWER, rows, K.shape[1]))
    F[0] = dy
    F[1] = hc * stages[0] - dy
    F[2] = 2.0 * dy - hc * (stages[N_STAGES] + stages[0])
    F[3:] = (D @ K.reshape(N_STAGES_EXTENDED, -1)).reshape(-1, K.shape[1], rows).transpose(
        0, 2, 1) * hc
    return F


def dense(y_old, F, x):
    """The continuous extension at x in [0, 1] of a step from ``y_old``
    with coefficients ``F`` (``y_old`` of shape (rows, components) with ``F``
    (INTERPOLATOR_POWER, rows, components), or one component: (rows,) with
    (INTERPOLATOR_POWER, rows))."""
    if y_old.ndim == 2:
        x = x[:, None]
    y = np.zeros_like(y_old)
    for i, f in enumerate(F[::-1]):
        y = (y + f) * (x if i % 2 == 0 else 1.0 - x)
    return y + y_old
