"""Regenerate the SYNTHETIC worked-example data of data/calibration (docs/data.md section 2).

No published compression curves of an HMX-based PBX could be found as text, so the worked
example fits model-made curves: the material-point driver at known parameters plus 1 % seeded
noise.  Run from the repository root:

    python data/calibration/make_synthetic.py

It writes synthetic_pbx_hmx95.csv and synthetic_pbx_hmx95.meta.toml beside this file.
"""

from __future__ import annotations

from pathlib import Path

from pbxmat.calibration.synthetic import SyntheticTest, write_synthetic
from pbxmat.parameters import load_parameters, shipped_file

#: the values the synthetic data are made with, on the v3 set (which starts from 2.8e5 and 150e6;
#: the v4 default's weak matrix, sigma0 12.7 MPa, is another material)
TRUTH = {"crack.K0": 2.0e5, "plasticity.sigma0": 180.0e6}

TESTS = [
    SyntheticTest("unconfined-200", 2.0e2, 293.0, "uniaxial-stress", 0.06),
    SyntheticTest("unconfined-2000", 2.0e3, 293.0, "uniaxial-stress", 0.06),
    SyntheticTest("confined-2000", 2.0e3, 293.0, "uniaxial-strain", 0.08),
]


def main() -> None:
    """Write the synthetic data set (deterministic: seed 0)."""
    here = Path(__file__).resolve().parent
    base = load_parameters(shipped_file("pbx_hmx95_v3.toml"))
    data = write_synthetic(here / "synthetic_pbx_hmx95.csv", base, TESTS,
                           truth=TRUTH, n_points=15, noise=0.01, seed=0)
    print(f"wrote {data.path} ({len(data.tests)} tests)")


if __name__ == "__main__":
    main()
