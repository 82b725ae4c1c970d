"""Help texts that name the registry's figures, filled in only when help is shown (so that the
CLI's modules import nothing but click at their top, and no list of names is written twice)."""

from __future__ import annotations

import inspect

import click


def figure_names() -> str:
    """``fig1, fig2, ..., claims``: the targets of ``fmnbench reproduce``, in the registry's
    order."""
    from fmnbench.registry import FIGURES

    return ", ".join(FIGURES)


def figure_table() -> str:
    """One line per target: its name and description (a click ``\\b`` block keeps the lines)."""
    from fmnbench.registry import FIGURES

    width = max(len(n) for n in FIGURES)
    return "\b\n" + "\n".join(f"{n.ljust(width)}  {e.description}" for n, e in FIGURES.items())


class RegistryHelp:
    """A mixin for click commands: ``{figures}`` and ``{figure_table}`` in the help text become
    :func:`figure_names` and :func:`figure_table` when the help is read."""

    @property
    def help(self):
        if self._help_template is None:
            return None
        # dedent the docstring first: the inserted lines carry no indentation of their own
        text = inspect.cleandoc(self._help_template)
        if "{figures}" in text:
            text = text.replace("{figures}", figure_names())
        if "{figure_table}" in text:
            text = text.replace("{figure_table}", figure_table())
        return text

    @help.setter
    def help(self, value):
        self._help_template = value


class RegistryHelpCommand(RegistryHelp, click.Command):
    """A click command whose help names the registry's figures."""
