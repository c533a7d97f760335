"""Double-precision reference model of the owmr control core.

Independent of the C sources: written from the paper (Kim, Suh & Han 2020,
sections 3.1-3.2) and docs/controller.md, in plain numpy floats, with no
fixed-point rounding and no saturating arithmetic except the bounds the
design itself prescribes. The pytest suites compare the fixed-point core
against it.
"""
