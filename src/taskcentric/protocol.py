"""The confirmation protocol (docs/PROTOCOL.md) as data the study reports read.

Each study has *development* cases, the ones somebody looked at while designing
the method, and *confirmation* cases, run once after the method was frozen at a
commit and reported whatever they show. A design change after a confirmation
run needs a new confirmation seed; the old run stays listed here (its figure
stays in the history table).

A study report asks :func:`role` whether its own run is a development or a
confirmation run, and :func:`confirmation_folders` for the confirmation runs
beside a development folder (``docs/chapter2_paper`` ->
``docs/chapter2_confirm_seed101``, ...), so the development report can lead with
the confirmation figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Confirmation:
    """One confirmation run.

    Attributes:
        seed: the study's ``--seed``.
        folder: its folder under ``docs/``.
        frozen_at: the commit whose method it ran (every file that decides an outcome).
        note: what the run is (e.g. "first confirmation").
    """

    seed: int
    folder: str
    frozen_at: str
    note: str = ""


@dataclass(frozen=True)
class StudyProtocol:
    """A study's development and confirmation cases.

    Attributes:
        study: "chapter2", "chapter3" or "chapter4".
        development_seeds: seeds whose runs were looked at while designing.
        development_folder: the development run's folder under ``docs/``.
        confirmations: the confirmation runs, oldest first.
        development_cases: the cases (people, participants, physics) looked at, in words.
    """

    study: str
    development_seeds: tuple[int, ...]
    development_folder: str
    confirmations: tuple[Confirmation, ...]
    development_cases: str = ""


MODEL_GAP_SEED = 303
"""The execution seed of the Chapter 4 model-gap confirmation (never used before it)."""

FROZEN_CH2_CH3 = "07c15f1"
"""The commit whose Chapter 2 and Chapter 3 methods the first confirmation runs ran."""

PROTOCOLS: dict[str, StudyProtocol] = {
    "chapter2": StudyProtocol(
        "chapter2", (0,), "chapter2_paper",
        (Confirmation(101, "chapter2_confirm_seed101", FROZEN_CH2_CH3, "first confirmation"),
         Confirmation(202, "chapter2_confirm_seed202", FROZEN_CH2_CH3, "first confirmation")),
        "seed 0 of the paper study (and every quick run, seed 0)"),
    "chapter3": StudyProtocol(
        "chapter3", (0,), "chapter3_paper",
        (Confirmation(101, "chapter3_confirm_seed101", FROZEN_CH2_CH3, "first confirmation"),
         Confirmation(202, "chapter3_confirm_seed202", FROZEN_CH2_CH3, "first confirmation")),
        "seed 0 of the paper study (and every quick run, seed 0); the mannequin and the "
        "randomized people of seed 0"),
    "chapter4": StudyProtocol(
        "chapter4", (0,), "chapter4",
        (Confirmation(303, "chapter4", "3aeb933",
                      "model gap: `dressing model-gap`, the committed plans"),),
        "the six built-in participants with the model's cloth, gown and arm dimensions; "
        "execution seed 0 with 5 deg of arm motion; the first held-out set of the "
        "feasibility classifier (compared designs)"),
}



def protocol(study: str) -> StudyProtocol:
    """The protocol of ``study`` (KeyError names the known studies)."""
    if study not in PROTOCOLS:
        raise KeyError(f"unknown study {study!r}; known: {', '.join(sorted(PROTOCOLS))}")
    return PROTOCOLS[study]


def role(study: str, seed: int) -> str:
    """"development", "confirmation" or "unregistered" for a run of ``study`` at ``seed``."""
    p = protocol(study)
    if seed in p.development_seeds:
        return "development"
    if any(c.seed == seed for c in p.confirmations):
        return "confirmation"
    return "unregistered"


def confirmation_folders(study: str, out: str | Path) -> list[tuple[Confirmation, Path]]:
    """The confirmation runs of ``study`` found beside the folder ``out`` (its parent holds
    ``docs/``' study folders), oldest first; those not (yet) run are left out."""
    parent = Path(out).resolve().parent
    found = []
    for c in protocol(study).confirmations:
        folder = parent / c.folder
        if folder.is_dir() and folder.resolve() != Path(out).resolve():
            found.append((c, folder))
    return found
