"""Every tolerance and discretisation choice of the exact solver and of the
root scanner, in one place, each with the reason for its value.

The defaults converge the traversal time to well below 1e-6 s (about 1e-12 s
on the reference car, about 1e-10 s on the hardest random vehicles fuzzed;
see tests/test_exact.py).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Accuracy:
    """Discretisation and tolerances of the exact solver."""

    # -- quadrature of the gripping run (t and s as integrals over speed) --------
    #: Gauss-Legendre nodes per panel.
    nodes: int = 10
    #: Panels per phase (uniform in the mapped variable w).
    panels: int = 3
    #: Panels over which a phase ending at a drag-limited top speed is
    #: integrated, graded geometrically in w up to ``root_span``.
    root_panels: int = 5
    #: w at which the speed equals the drag-limited top speed to rounding:
    #: v* - v = (v* - lo) exp(-36) ~ 2e-16 (v* - lo).
    root_span: float = 36.0
    #: Where v* - v < root_switch (v* - lo), a(v) is taken from its Taylor
    #: expansion about v* (a(v) itself is then lost in rounding).
    root_switch: float = 1e-5
    #: Step of the one-sided differences for a'(b) and a''(b) at a phase's
    #: end, as a fraction of the phase: small enough for the Taylor
    #: expansion, large enough that rounding (1e-16 / 1e-8 relative to a'')
    #: stays below 1e-8 of it.
    slope_step: float = 1e-4
    #: Panels on which dt/dw varies by more than this factor between their
    #: nodes are checked by halving (elsewhere it varies by 2 at most).
    refine_spread: float = 3.0
    #: A panel whose integrand keeps more than this share in its two highest
    #: Legendre coefficients is checked by halving too (on the reference
    #: car's panels it is 7e-9 in the median and 3e-4 at most).
    refine_tail: float = 1e-3
    #: A halved panel is accepted when its halves add up to it within this
    #: fraction of the pair's time and distance in the phase.
    refine_tol: float = 1e-13
    #: The most halvings of one panel, and the most panels of one phase (a
    #: car that cannot quite move off would otherwise make 15,807 panels).
    refine_levels: int = 40
    refine_panels: int = 256
    #: Panels per phase where a phase of a car with the parts' shift
    #: (``cvt_model = "parts"``) is integrated: the interpolant of the shift
    #: curve (eq R2) is a Chebyshev series of degree 32, whose wiggles 3
    #: panels of 10 nodes leave 2e-8 s out in the built-in GX9's time; 24
    #: bring it within 1e-11 s of an adaptive quadrature.
    parts_shift_panels: int = 24
    #: The most Newton iterations for s(v) = distance (quadratic convergence
    #: from a first guess inside one panel: linear in w, or as the square
    #: root where the panel starts from rest and s grows as w^2; each design
    #: stops once it has converged, whatever batch it is in) ...
    newton: int = 8
    #: ... and the relative change in w below which Newton has converged
    #: (a few units in the last place of w): the last move, or the next one
    #: as the quadratic convergence predicts it from the last two (which
    #: saves the iteration that would only confirm it).
    newton_tol: float = 4e-16

    # -- the root scanner (top speed, slip onset) --------------------------------
    #: Samples per phase at which eq 15 and the slip margin are checked for a
    #: sign change before the root is polished. Within a phase eq 15 is a
    #: quadratic or quartic in v (a rational function while shifting), so a
    #: sign change can only hide between samples as a near-double root closer
    #: than 1/samples of the phase.
    samples: int = 48
    #: Samples per phase of a first, coarse look; only the designs where these
    #: cannot rule out a sign change between them (by the second differences)
    #: are sampled again at ``samples``.
    coarse_samples: int = 12
    #: The fewest designs for which the scanner takes the coarse look first
    #: (below it a second pass costs more than it saves).
    coarse_min: int = 64
    #: Iterations of the Illinois root polish, and the bracket width (in the
    #: unit interval) at which it stops: 48 halvings reach 1e-15.
    root_iterations: int = 48
    root_tol: float = 1e-15
    #: After a slide the tyres grip where the slip margin (eq 15 - eq 28) has
    #: come down to zero; evaluated again at that very speed it may come out
    #: a rounding error above zero, and a new slide of no length would start,
    #: over and over. So a gripping stretch that follows a slide slips again
    #: only once the margin exceeds this [m/s^2], a billionth of g: far below
    #: anything the model resolves, far above rounding (about 1e-15 of the
    #: accelerations).
    regrip_margin: float = 1e-8

    # -- the sliding tyres (DOP853) ----------------------------------------------
    #: Tolerances of the sliding system's integrator (per step, as
    #: solve_ivp's): traversal times to ~1e-12 s for the reference car and
    #: ~1e-10 s for the hardest random vehicles found.
    rtol: float = 1e-11
    atol: float = 1e-11
    #: First trial step of that integrator [s] (it adapts from there).
    first_step: float = 1e-4
    #: Its longest step [s]. Events are found from the signs at the ends of a
    #: step, so one that comes and goes within a step would be missed; while
    #: the wheels slide with no sliding speed the solution is so smooth that
    #: steps would otherwise grow to seconds.
    max_step: float = 0.05
    #: ... except where every event of a sliding row is linear in the state
    #: (grip, the surface speed's phase boundaries, the car at rest): there a
    #: step may reach this share of the time each would take to reach zero at
    #: its present rate (to come and go within the step, an event's function
    #: would have to more than double its rate of approach and turn back),
    #: up to ``max_free_step`` [s].
    event_reach: float = 0.25
    max_free_step: float = 5.0
    #: The most slides (each followed by gripping again) one run may have
    #: before it is stopped as not covering the distance. Real runs have one
    #: or two; a guard, so that no run is left to hang.
    max_slides: int = 10_000

    # -- batches -----------------------------------------------------------------
    #: Designs per block of a gripping pass: blocks of this size keep the
    #: (designs x nodes) arrays in cache.
    block: int = 2048
    #: From this many designs on, a batch is shared out to worker processes, where they are asked for
    #: (below it, the handover costs more than the second core gains).
    process_min: int = 2048
    #: The most designs solved at once in one process: bounds the memory of
    #: a batch (the scan holds about 4 pairs x 48 samples a design) and keeps
    #: the time per design flat however large the batch.
    chunk: int = 16384


DEFAULT_ACCURACY = Accuracy()
