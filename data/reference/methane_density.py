"""Writes methane_density.csv: methane's density and isothermal bulk
modulus on a grid of seafloor states, from CoolProp's implementation of
Setzmann & Wagner (1991), the reference equation the NIST Webbook tables
are computed from. The table is what src/materials/methane.rs is tested
against (tests/methane_eos.rs); rerun with `pip install CoolProp==8.1.0`
and `python3 data/reference/methane_density.py`."""

import csv
import pathlib

import CoolProp.CoolProp as CP

TEMPERATURES_C = [0.0, 4.0, 10.0, 20.0, 40.0]
PRESSURES_MPA = [0.1, 1.0, 5.0, 10.0, 20.0, 40.0, 100.0]

out = pathlib.Path(__file__).with_name("methane_density.csv")
with out.open("w", newline="") as f:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(["temperature_K", "pressure_Pa", "density_kg_m3", "bulk_modulus_Pa"])
    for tc in TEMPERATURES_C:
        t = tc + 273.15
        for p_mpa in PRESSURES_MPA:
            p = p_mpa * 1e6
            rho = CP.PropsSI("D", "T", t, "P", p, "Methane")
            kappa = CP.PropsSI("isothermal_compressibility", "T", t, "P", p, "Methane")
            w.writerow([f"{t:.2f}", f"{p:.6e}", f"{rho:.10e}", f"{1.0 / kappa:.10e}"])
