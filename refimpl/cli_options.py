"""The options the ``refimpl`` commands share: one-line usage errors, a help that shows every default, the
readings' flags (one per row of the catalogue, :data:`refimpl.readings.CATALOGUE`), ``--profile`` and
``--set NAME=VALUE``, and how the given ones are read into a mission's options (A-180, A-241).
"""

from __future__ import annotations

import argparse
import textwrap
from typing import Any, NoReturn

from .options import CHOICES, MissionOptions
from .readings import CATALOGUE, PROFILES, TRAINING_READINGS, profile
from .readings import READINGS as SOURCE_READINGS
from .training_profiles import TRAINED_CONSENSUS_READINGS, TRAINED_MODEL_READINGS

__all__ = [
    "CliError",
    "Parser",
    "chosen_options",
    "chosen_readings",
    "formatter",
    "mission_options",
    "profile_options",
    "settings",
]


class CliError(ValueError):
    """A user error: printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (the usage stays behind ``--help``)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"refimpl: error: {message} (see {self.prog} --help)\n")


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and epilogs as written; every option that has a default says it; no line breaks
    inside a hyphenated value (``same-step``)."""

    def _split_lines(self, text: str, width: int) -> list[str]:
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        hidden = action.default is None or action.default is False or action.default == argparse.SUPPRESS
        shown = not hidden and "default" not in text
        if shown and action.option_strings and action.nargs != 0:
            text += " (default: %(default)s)"
        return text


def formatter(prog: str) -> argparse.HelpFormatter:
    return HelpFormatter(prog, max_help_position=32)


_CATALOGUE = {reading.name: reading for reading in CATALOGUE}


def _reading_help(name: str) -> str:
    """A reading flag's help, from its row of the catalogue: what it selects, its values (with their
    meanings where they need words), its register id and the profiles' values (A-180)."""
    reading = _CATALOGUE[name]
    if reading.meanings:
        values = "; ".join(f"{v} = {m}" for v, m in zip(reading.values, reading.meanings, strict=True))
        return f"{reading.summary}: {values} ({reading.register}) (default: {reading.default})"
    values = " | ".join(reading.values)
    return f"{reading.summary}: {values} ({reading.register}; companion: {reading.companion})"


def mission_options(parser: argparse.ArgumentParser) -> None:
    defaults = MissionOptions()
    parser.add_argument(
        "--l",
        type=int,
        default=defaults.l,
        help="Eq. (12): a sub-environment with fewer agents left ends the mission",
    )
    readings = parser.add_argument_group(
        "readings of the open passages",
        "Each flag selects one reading (docs/ambiguities.md, by register id). The first value\n"
        "is the paper profile's and the default; the companion profile's is named.",
    )
    for name, allowed in CHOICES.items():
        flag = f"--{name.replace('_', '-')}"
        readings.add_argument(flag, choices=allowed, metavar="VALUE", help=_reading_help(name))
    parser.add_argument(
        "--max-steps",
        type=int,
        default=defaults.max_steps,
        help="an agent retires after this many of its steps (A-064)",
    )
    parser.add_argument(
        "--allow-fixed-outcome",
        action="store_true",
        help="run missions whose Eq. (12) holds before the first step (refused otherwise, A-192)",
    )
    profile_options(parser)


def profile_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--profile",
        choices=tuple(PROFILES),
        default="paper",
        help="the readings' profile: paper, or companion (the authors' code); it sets the defaults of the "
        "reading flags (A-180)",
    )
    parser.add_argument(
        "--set",
        dest="readings",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="one reading on top of the profile (repeatable): "
        + ", ".join(r.name for r in (*SOURCE_READINGS, *TRAINING_READINGS))
        + "; training takes the training readings and "
        + ", ".join(r.name for r in (*TRAINED_MODEL_READINGS, *TRAINED_CONSENSUS_READINGS)),
    )


_TRAINING_ONLY = {reading.name for reading in TRAINING_READINGS}
_TRAINED = _TRAINING_ONLY | {r.name for r in (*TRAINED_MODEL_READINGS, *TRAINED_CONSENSUS_READINGS)}


def settings(args: argparse.Namespace, training: bool) -> dict[str, str]:
    """The --set NAME=VALUE pairs for training (``training``; ``train`` gets all, ``reproduce --train`` the
    training and trained model readings, A-241) or for evaluation (all but the training readings, which
    are refused without training: never ignored)."""
    pairs = {}
    for item in args.readings:
        name, sep, value = item.partition("=")
        if not sep:
            raise CliError(f"--set={item!r}: must be NAME=VALUE")
        if not training and name.strip() in _TRAINING_ONLY and not getattr(args, "train", False):
            raise CliError(f"--set={item}: a training reading: give it to train or reproduce --train")
        pairs[name.strip()] = value.strip()
    if training:
        return {n: v for n, v in pairs.items() if n in _TRAINED or args.command != "reproduce"}
    return {n: v for n, v in pairs.items() if n not in _TRAINING_ONLY}


def chosen_readings(args: argparse.Namespace) -> dict[str, Any]:
    """The profile's readings, then each --set, then each reading flag given, all checked (A-180)."""
    overrides = settings(args, training=False)
    flags = {name: getattr(args, name) for name in CHOICES if getattr(args, name, None) is not None}
    consensus = {"consensus": flags.pop("consensus")} if "consensus" in flags else {}
    return profile(args.profile, overrides | flags) | consensus


def chosen_options(args: argparse.Namespace) -> dict[str, Any]:
    chosen = {"l": args.l, "max_steps": args.max_steps, "allow_fixed_outcome": args.allow_fixed_outcome}
    return chosen | chosen_readings(args)
