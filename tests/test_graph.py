"""The plain-types layer: Kind codes, the Graph invariants."""

import numpy as np

import fmnbench as fb
from fmnbench.graph import KIND_NAMES, Kind


def test_kind_codes_labels_and_header():
    assert [int(k) for k in Kind] == [0, 1, 2, 3]
    assert [k.label for k in Kind] == ["clique", "adjacent", "isolated", "bridge"]
    assert KIND_NAMES == ("clique", "adjacent", "isolated", "bridge")
    assert Kind.header() == "kind(0=clique;1=adjacent;2=isolated;3=bridge)"
    assert fb.Kind is Kind and Kind(np.int8(3)) is Kind.BRIDGE


def test_kind_names_and_counts():
    p = np.array([[0, 0], [1, 0], [0, 1.0]])
    g = fb.Graph.from_edges(p, [[0, 1], [1, 2]], kinds=[Kind.CLIQUE, Kind.BRIDGE])
    assert g.kind_names() == ["clique", "bridge"]
    assert g.kind_counts() == {"clique": 1, "adjacent": 0, "isolated": 0, "bridge": 1}
