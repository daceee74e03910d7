r"""Chapter 6: leader-follower synchronization and formation control.

Submodules

* :mod:`.sync` - Section 6.2, two rigid bodies: leader PD+ (3.14)/(3.15) with the
  synchronizing follower (6.6) (Theorem 6.1), leader sliding (3.16)/(3.17) with the
  follower (6.7) (Theorem 6.2), the tracking-only follower for comparison, the
  alternative relative reference (6.3)-(6.4) and the functionals (6.29)-(6.30).
* :mod:`.rotational` - Section 6.3.1, hybrid relative-attitude law (6.8)-(6.15) in
  cascade with the leader's hybrid sliding law (4.15)-(4.17), on the HyEQ engine of
  :mod:`toolbox.sim.hybrid` (and a compiled fixed-step (t, j) path for measurement noise).
* :mod:`.translational` - Sections 6.3.2 and 6.4: the sliding law (6.19)-(6.21)
  (Theorem 6.4, with the ultimate bound of (B.281)-(B.282)), the per-axis exponential
  law with I^2 action (6.23)-(6.28) (Theorem 6.5) and the scalar exponential law (6.31),
  on the leader-orbit model (2.62); a compiled batched campaign for Table 6.4.
* :mod:`.sixdof` - rotation and translation stacked (Kristiansen et al. 2008).
* :mod:`.output_feedback` - future work 9.2.2: velocity-free synchronization, both bodies on the
  Corollary 3.2 controller-observer (3.30)-(3.32), the follower with the (6.6) coupling from
  estimates; a demonstration by simulation, no proof claimed.
* :mod:`.scenario` - the ``synchronization`` and ``formation`` scenario kinds.
"""
