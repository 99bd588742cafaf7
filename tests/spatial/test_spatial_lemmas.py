"""derive/spatial/pipeline.py's numerical lemmas can fail: broken C and Y are refuted."""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import pytest

from derive.description import load_description
from derive.spatial.pipeline import SpatialDerivation

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def elbow3():
    der = SpatialDerivation(load_description(ROOT / "robots" / "elbow3.yaml"))
    return der, der.functions()


def replaced(der, funcs, name, build):
    out = []
    for f in funcs:
        if f.name() == der.prefix + name:
            args = [ca.SX.sym(f.name_in(i), f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
            f = ca.Function(f.name(), args, [build(f, args)], [f.name_in(i) for i in range(f.n_in())], [f.name_out(0)])
        out.append(f)
    return out


def test_the_emitted_functions_satisfy_the_lemmas(elbow3):
    der, funcs = elbow3
    assert all(der.lemmas(funcs).values())


def test_a_symmetric_term_added_to_C_breaks_skew_symmetry(elbow3):
    """C^T would not do: Hdot - 2C^T has the same symmetric part as Hdot - 2C."""
    der, funcs = elbow3
    lemmas = der.lemmas(replaced(der, funcs, "C", lambda f, a: f(*a) + 0.01 * ca.DM.eye(3)))
    assert lemmas["skew_symmetry"] is False and lemmas["inertia_symmetric"] is True


def test_a_scaled_Y_column_breaks_the_regressor_identities(elbow3):
    der, funcs = elbow3

    def scaled(f, a):
        Y = f(*a)
        return ca.horzcat(Y[:, :7], 1.01 * Y[:, 7], Y[:, 8:])     # YY1: link 1 turns about y1
    lemmas = der.lemmas(replaced(der, funcs, "Y", scaled))
    assert lemmas["regressor_identity"] is False and lemmas["skew_symmetry"] is True


def test_an_asymmetric_H_is_refuted(elbow3):
    der, funcs = elbow3
    lemmas = der.lemmas(replaced(der, funcs, "H", lambda f, a: f(*a) + ca.DM([[0, 1e-3, 0], [0, 0, 0], [0, 0, 0]])))
    assert lemmas["inertia_symmetric"] is False
