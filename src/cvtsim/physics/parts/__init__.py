"""The CVT from its parts (docs/cvt-parts.md): the primary's flyweights, ramp
and spring (``primary``), the belt's geometry and forces (``belt``), the
secondary's springs and helix (``secondary``), and the static shift curve
they make together (``shift``). Pure numpy functions, SI (engine speeds in
rpm only where the shift curve meets the rest of cvtsim).
"""
