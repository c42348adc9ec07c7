"""The constitutive model of one material point (docs/model.md sections 1-6 and 8).

One module per concept: ``tensors`` (Voigt algebra), ``state`` (the state vector's layout),
``viscoelastic`` (Visco-SCRAM deviator), ``dominant_crack`` (the five crack types),
``crack_growth`` (the growth law), ``gurson`` (porous plasticity), ``eos`` (porous
Mie-Grueneisen), ``porosity`` (collapse and distortion), ``thermal`` (bulk temperature and
reaction), ``model`` (``MaterialModel``: the coupled rates), ``elastic`` (the linear-elastic
material of the analytic checks) and ``update`` (the explicit update of n points at given strain
rates, which the drop-weight models call).  Imports only ``pbxmat.parameters``,
``pbxmat.errors``, ``pbxmat.kernel_status`` and ``pbxmat.linalg`` from the rest of the package.
"""
