"""Figure 4 from saved data: RG(r) and RFMN(r) of the scenario."""

from .fig34 import plot_pair


def plot(out):
    return plot_pair(out, "fig4", ("rg", "rfmn"))
