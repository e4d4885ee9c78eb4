"""Program GAIN (Dockhorn 1976, sections II.B and III.A.1): the design that fills a gain table.

- `linear_model`: the two-degree-of-freedom heave-pitch model (G, B) of a vehicle file, two variants;
- `riccati`: the algebraic Riccati equation (single cases by scipy, a whole table batched), the backward
  integration of eq. (12) and the settle times;
- `tabulate`: `gain_table(vehicle, variant)`, the whole table FF over the schedule;
- `plots`: F(I, J) against time as the thesis's Figs. 4 and 5.

The table format (reading a table needs numpy only) is `controller_fmu.gain_table`; the command line is
`python -m controller_fmu.design.gains`. Derivation and checks: docs/gains.md.
"""
