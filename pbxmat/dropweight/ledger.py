"""Energy ledger of the drop-weight column (docs/model.md section 10).

Each term once, at every time:

    EK = KE_hammer + KE_column + E_el_pillars + E_el_tablet + E_sleeve
         + W_ve + W_p + W_cr + W_friction_wall + W_contact

E_el_tablet is the tablet's stress work integral(sigma : D dV dt) less the dissipated W_ve, W_p,
W_cr (the material API has no stored-energy function), so the closure tests the column: the
momentum balance, the material stress work, the sleeve energy and the friction work must add up
to EK.  W_contact is the (small) kinetic energy lost when two contact nodes merge with
conserved momentum.  Reported beside the ledger, not added: the face friction work (the model
neglects its effect on the mechanics, docs/model.md section 9, so it is not drawn from EK) and the
tablet
stress work itself.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray

LEDGER_TERMS = ("KE_hammer", "KE_column", "E_el_pillars", "E_el_tablet", "E_sleeve", "W_ve",
                "W_p", "W_cr", "W_friction_wall", "W_contact")
BESIDE_TERMS = ("W_friction_face", "W_tablet_stress")
#: the r-z model's ledger: its face friction acts on the mechanics, so its work is in the sum
RZ_LEDGER_TERMS = (*LEDGER_TERMS, "W_friction_face")


def ledger_from_samples(time: NDArray[np.float64], raw: dict[str, NDArray[np.float64]],
                        EK: float, terms: tuple[str, ...] = LEDGER_TERMS
                        ) -> dict[str, NDArray[np.float64]]:
    """The ledger rows at the sample times [s] from the column's raw samples [J] (docs/model.md
    section 10).

    ``raw`` holds the state energies KE_hammer, KE_column, E_el_pillars, E_sleeve and the
    running integrals W_ve, W_p, W_cr, W_friction_wall, W_contact, W_friction_face and
    W_tablet_stress.  Returns every ledger term, E_el_tablet (the stress work less the
    dissipated terms), ``total`` (their sum), ``residual`` = EK - total and the beside-terms,
    keyed as LEDGER_TERMS, with ``time``; ``terms`` are those summed (LEDGER_TERMS, or
    RZ_LEDGER_TERMS with the face friction).
    """
    rows = {"time": np.asarray(time, dtype=float)}
    rows.update({k: raw[k] for k in ("KE_hammer", "KE_column", "E_el_pillars")})
    rows["E_el_tablet"] = raw["W_tablet_stress"] - raw["W_ve"] - raw["W_p"] - raw["W_cr"]
    rows["E_sleeve"] = raw["E_sleeve"]
    for term in ("W_ve", "W_p", "W_cr", "W_friction_wall", "W_contact"):
        rows[term] = raw[term]
    for term in BESIDE_TERMS:
        rows[term] = raw[term]
    total = np.zeros_like(rows["time"])
    for term in terms:
        total = total + rows[term]
    rows["total"] = total
    rows["residual"] = EK - total
    return rows


def ledger_table(energy: dict[str, NDArray[np.float64]], EK: float) -> pd.DataFrame:
    """Energy ledger over time as a table with unit-labelled columns (energy.csv)."""
    table = {"time [s]": energy["time"]}
    for key in (*LEDGER_TERMS, "total", "residual", *BESIDE_TERMS):
        table[f"{key} [J]"] = energy[key]
    table["EK [J]"] = np.full(len(energy["time"]), EK)
    return pd.DataFrame(table)


def closure_error(energy: dict[str, NDArray[np.float64]], EK: float) -> float:
    """Largest |EK - sum of the ledger terms| over time, as a fraction of EK [-]."""
    return float(np.max(np.abs(energy["residual"])) / EK)
