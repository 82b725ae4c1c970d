"""Figure 3 from saved data: RGG(r) and RD(r) of the scenario."""

from .fig34 import plot_pair


def plot(out):
    return plot_pair(out, "fig3", ("rgg", "rd"))
