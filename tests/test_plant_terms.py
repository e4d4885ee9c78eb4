"""The term table (plant_fmu.terms) against the vehicle file's coefficient list, and the generated code
against the table: every term names a known coefficient of its own equation with the product the vehicle
file states for it, and the compiled right-hand side adds exactly that product to exactly that equation."""

import dataclasses
import math
import re
from collections import Counter

import numpy as np
import pytest

from plant_fmu.dynamics import PlantModel, derivatives
from plant_fmu.equations import factor_expressions
from plant_fmu.terms import ADDED_MASS, DERIVED_FACTORS, EQUATIONS, PRIMARY_FACTORS, TERMS, U_FLOOR
from plant_fmu.vehicle import COEFFICIENTS, bundled_vehicles, load_vehicle

# What each derived factor stands for, in the symbols of the COEFFICIENTS notation ("u q ds (n'-1)"):
# our reading of DERIVED_FACTORS, written independently of the generated code.
SYMBOLS_OF = {"uu": {"u": 2}, "abs_p": {"|p|": 1}, "abs_w": {"|w|": 1}, "vw": {"sqrt(v^2+w^2)": 1},
              "n1u": {"(n'-1)": 1, "u": 1}, "n1": {"(n'-1)": 1}}


def notation_symbols(text: str) -> Counter:
    """The product COEFFICIENTS writes as e.g. "u^2 ds (n'-1)" as a multiset of symbols."""
    out = Counter()
    for token in re.sub(r"\((resistance)\)", "", text).split():
        if token[0] in "(|" or token.startswith("sqrt("):  # one symbol: (n'-1), |p|, sqrt(v^2+w^2)
            out[token] += 1
            continue
        name, _, power = token.partition("^")
        out[name] += int(power) if power else 1
    return out


def term_symbols(factors) -> Counter:
    out = Counter()
    for f in factors:
        out.update(SYMBOLS_OF.get(f, {f: 1}))
    return out


def test_every_term_names_a_known_coefficient_of_its_own_equation():
    for t in TERMS:
        assert t.equation in EQUATIONS, t
        assert t.coefficient in COEFFICIENTS, f"{t}: no such coefficient in plant_fmu.vehicle.COEFFICIENTS"
        assert COEFFICIENTS[t.coefficient][0] == t.equation, t


def test_every_coefficient_is_named_by_one_term_or_is_added_mass():
    named = Counter(t.coefficient for t in TERMS)
    assert [c for c, n in named.items() if n > 1] == []
    unnamed = set(COEFFICIENTS) - set(named)
    assert unnamed == set(ADDED_MASS)
    assert len(ADDED_MASS) == len(set(ADDED_MASS))


@pytest.mark.parametrize("name", ADDED_MASS)
def test_added_mass_coefficients_multiply_accelerations_and_go_into_the_mass_matrix(name):
    assert COEFFICIENTS[name][2].endswith("dot")
    v = load_vehicle()
    changed = dataclasses.replace(v, coef={**v.coef, name: v.prime(name) + 0.001})
    diff = changed.mass_matrix() - v.mass_matrix()
    assert np.count_nonzero(diff) == 1 and diff[EQUATIONS.index(COEFFICIENTS[name][0])].any()


@pytest.mark.parametrize("term", TERMS, ids=lambda t: t.coefficient)
def test_each_term_multiplies_the_product_the_vehicle_file_states(term):
    assert term_symbols(term.factors) == notation_symbols(COEFFICIENTS[term.coefficient][2])


def test_factors_are_declared_and_have_an_expression():
    used = {f for t in TERMS for f in t.factors}
    assert used <= set(PRIMARY_FACTORS) | set(DERIVED_FACTORS)
    assert set(DERIVED_FACTORS) == set(SYMBOLS_OF) == set(factor_expressions(load_vehicle()))


@pytest.mark.parametrize("name", bundled_vehicles())
def test_every_non_zero_coefficient_of_a_bundled_vehicle_is_used(name):
    v = load_vehicle(name)
    used = {t.coefficient for t in TERMS} | set(ADDED_MASS)
    assert [c for c, x in v.coef.items() if x != 0.0 and c not in used] == []


def _factor_values(x, inputs, loading_factor):
    """Each factor's value from its meaning (not from the generated code)."""
    u, v, w, p, q, r = x[:6]
    ds, db, dr, uc = inputs
    n_prime_minus_1 = (uc / u - 1.0) * loading_factor
    assert abs(u) > U_FLOOR
    return {"u": u, "v": v, "w": w, "p": p, "q": q, "r": r, "ds": ds, "db": db, "dr": dr, "uu": u ** 2,
            "abs_p": abs(p), "abs_w": abs(w), "vw": math.hypot(v, w), "n1u": n_prime_minus_1 * u,
            "n1": n_prime_minus_1}


@pytest.mark.parametrize("term", TERMS, ids=lambda t: t.coefficient)
def test_the_generated_code_adds_each_term_to_its_equation_alone(term):
    """A vehicle with only this hydrodynamic coefficient against one without it: Z = A * DOT changes by
    rho/2 L^k C' * product in the term's equation and nowhere else."""
    base = load_vehicle()
    bare = dataclasses.replace(base, coef={c: base.prime(c) for c in ADDED_MASS}, cross_flow=None)
    with_term = dataclasses.replace(bare, coef={**bare.coef, term.coefficient: 0.01})
    x = [7.0, 0.4, -0.3, 0.02, -0.015, 0.01, 0.0, 0.0, 30.0, 0.05, -0.04, 0.3]
    inputs = (0.1, -0.2, 0.15, 7.9)
    a = base.mass_matrix()

    def z(vehicle):
        return a @ np.array(derivatives(0.0, x, inputs, PlantModel.from_vehicle(vehicle))[:6])

    change = z(with_term) - z(bare)
    expected = np.zeros(6)
    values = _factor_values(x, inputs, base.loading_factor)
    expected[EQUATIONS.index(term.equation)] = with_term.dimensional(term.coefficient) * math.prod(
        values[f] for f in term.factors)
    scale = np.abs(z(bare)).max() + abs(expected).max()
    np.testing.assert_allclose(change, expected, rtol=0, atol=1e-11 * scale)
    assert abs(expected).max() > 1e-6 * scale  # the term is large enough to be seen
