"""Mechanics of the stretched sheet: elastica ribbons, boundary models, the forward model.

One job per module, lowest first (each imports only those above it):

* ``arguments``: argument checks of the numerics (``ValueError``: a caller's bug);
* ``elliptic``: unchecked special-function kernels (``R_D``, theta series);
* ``elastica``: the closed-form ribbon shape and its inverses (``m`` from ratios);
* ``ribbon_energy``: bending stiffness, energy and end load of a ribbon;
* ``geodesic_fit``: the elastica fitted to a measured cross-section;
* ``boundary``: the boundary ribbon's reference discretisation;
* ``boundary_state``: a deformed boundary (vertices, joints, bending energy);
* ``kinematic``: the affine-map model of the stretched boundary;
* ``equilibrium``: the energy model (SQP equilibria, continuation with retries);
* ``sqp``: the small SQP solver the energy model uses (scipy's SLSQP its fallback);
* ``surface``: ribbon tilt and placement, Gaussian curvature, meshes;
* ``forward``: the forward model's API (``predict``, ``sweep``, ``Prediction``);
* ``buckling``: sequential buckling along a strain path;
* ``materials``: sheet material presets.
"""
