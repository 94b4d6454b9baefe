"""The instruction sheet of a dressing plan, for the person or a caregiver (``instructions.html``).

One self-contained HTML page (inline CSS, no scripts, no external resources;
pictures by relative path): what the robot will do and how to stop it, the
order of the steps, then per step what happens, the arm pose to hold in plain
words (:func:`describe_pose`, built from the pose quantities of
:func:`taskcentric.dressing.rom.pose_quantities`) and the pictures of
:func:`taskcentric.dressing.plan_views.render_plan_views`. Accessibility: a
``lang`` attribute, headings in order (h1, h2, h3), alt text describing the pose
on every picture, large type, high contrast, a print style.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from taskcentric.dressing.arm import DOF_NAMES, SIDES, arm_directions, azimuth_deg
from taskcentric.dressing.rom import pose_quantities
from taskcentric.errors import InvalidInputError

FORCE_STOP_N = 10.0
"""The force on the arm [N] above which the robot stops (original_system.md §9)."""
SUBTASK_WORDS = {"forearm": "forearm", "upper_arm": "upper arm", "whole_arm": "whole arm"}
VIEW_WORDS = {"front": "Front view", "side": "Side view", "top": "View from above"}


def _round(v: float, step: int = 5) -> int:
    return int(step * round(abs(v) / step))


def _direction(lateral: float) -> str:
    """Words for a horizontal direction: ``lateral`` [deg] from straight ahead, positive
    out to the arm's own side, negative across the body."""
    a = abs(lateral)
    if a <= 10:
        return "straight ahead"
    if lateral < 0:
        return "forward and across your body" if a <= 60 else "across your body"
    if a <= 30:
        return "forward, a little out to the side"
    if a <= 60:
        return "forward and out to the side (in between)"
    if a <= 105:
        return "out to the side"
    return "out to the side and a little back"


def _lateral(side: str, direction) -> float:
    """Azimuth [deg] toward the arm's own side (nan for a vertical direction)."""
    az = azimuth_deg(direction)
    return az if side == "left" else -az


def _height(elev: float) -> str:
    """Words for an upper arm's height from its elevation [deg] above horizontal."""
    if elev <= -75:
        return "down by your side"
    if elev < -12:
        return f"about {_round(elev)}° below shoulder height"
    if elev <= 12:
        return "at shoulder height"
    return f"raised about {_round(elev)}° above shoulder height"


def _elbow(deg: float) -> str:
    if deg < 10:
        return "Keep the elbow straight."
    if deg < 35:
        return f"Bend the elbow a little (about {_round(deg)}°)."
    if deg < 75:
        return f"Bend the elbow about halfway (about {_round(deg)}°)."
    if deg <= 105:
        return f"Bend the elbow to about a right angle ({_round(deg)}°)."
    return f"Bend the elbow strongly (about {_round(deg)}°)."


def _forearm(side: str, q_deg: Sequence[float], elev: float) -> str:
    _, fa = arm_directions(q_deg, side)  # type: ignore[arg-type]
    lat = _lateral(side, fa)
    if elev <= -75:
        return "Your forearm hangs down."
    if elev >= 75:
        return "Your forearm points up."
    where = "" if math.isnan(lat) else _direction(lat)
    if abs(elev) <= 10:
        return f"Your forearm points {where}, level." if where else "Your forearm is level."
    if elev > 0:
        tilt = "slightly up" if elev <= 30 else "up"
    else:
        tilt = "slightly down" if elev >= -30 else "down"
    tilt = f"{tilt} (about {_round(elev)}°)"
    return f"Your forearm points {where} and {tilt}." if where else f"Your forearm points {tilt}."


def describe_pose(side: str, q_deg: Sequence[float]) -> str:
    """The arm pose ``q_deg`` (shoulder_x, shoulder_y, shoulder_z, elbow) [deg] of the
    ``side`` arm in plain words for the person: the upper arm's direction (straight
    ahead / out to the side / in between / across the body) and height (down by your
    side, N° below shoulder height, at shoulder height, raised), the elbow's bend
    (straight, a little, about halfway, a right angle, strongly) and where the forearm
    points (level, slightly up or down), angles rounded to 5°.

    Example: ``describe_pose("right", (90, 90, 0, 0))`` -> "Raise your right arm straight
    ahead to shoulder height. Keep the elbow straight. Keep your wrist straight, in line
    with your forearm, and your hand relaxed."
    """
    if side not in SIDES:
        raise InvalidInputError("arm side", side, choices=SIDES)
    q = [float(v) for v in q_deg]
    if len(q) != 4 or not all(math.isfinite(v) for v in q):
        raise InvalidInputError("arm angles", list(q_deg), "four finite angles [deg]")
    qty = pose_quantities(q, side)  # type: ignore[arg-type]
    ua_elev, fa_elev = qty["upper_arm_elevation_deg"], qty["forearm_elevation_deg"]
    elbow = qty["elbow_deg"]
    ua, _ = arm_directions(q, side)  # type: ignore[arg-type]
    lat = _lateral(side, ua)
    straight = elbow < 10
    limb = "arm" if straight else "upper arm"
    if ua_elev <= -75 or math.isnan(lat):
        first = (f"Let your {side} {limb} hang down by your side." if ua_elev < 0
                 else f"Raise your {side} {limb} straight up.")
    else:
        where = _direction(lat)
        height = _height(ua_elev)
        verb = "Hold" if ua_elev < -45 else "Raise"
        if where == "straight ahead" and height == "at shoulder height":
            first = f"Raise your {side} {limb} straight ahead to shoulder height."
        elif height == "at shoulder height":
            first = f"Raise your {side} {limb} {where}, to shoulder height."
        else:
            first = f"{verb} your {side} {limb} {where}, {height}."
    parts = [first, _elbow(elbow)]
    if not straight:
        parts.append(_forearm(side, q, fa_elev))
    parts.append("Keep your wrist straight, in line with your forearm, and your hand relaxed.")
    return " ".join(parts)


def what_happens(side: str, subtask: str) -> str:
    """What the robot does in a subtask, in plain words."""
    if subtask == "forearm":
        return (f"The robot will pull the {side} sleeve over your {side} hand and along "
                "your forearm, up to the elbow.")
    if subtask == "upper_arm":
        return (f"The robot will pull the {side} sleeve from your elbow up your {side} "
                "upper arm and over your shoulder.")
    if subtask == "whole_arm":
        return (f"The robot will pull the {side} sleeve over your {side} hand, along the "
                "whole arm and over your shoulder.")
    raise InvalidInputError("subtask", subtask, choices=tuple(SUBTASK_WORDS))


def robot_place(sub: Mapping) -> str:
    """Where the robot's base stands relative to the person, in words ("in front of you,
    to your right"), from the subtask's ``base`` {x, y} [m] in the person frame."""
    try:
        x, y = float(sub["base"]["x"]), float(sub["base"]["y"])
    except (KeyError, TypeError, ValueError):
        return "beside you"
    words = []
    if x > 0.3:
        words.append("in front of you")
    elif x < -0.3:
        words.append("behind you")
    if y < -0.3:
        words.append("to your right")
    elif y > 0.3:
        words.append("to your left")
    return " and ".join(words) if words else "beside you"


def _q(sub: Mapping) -> list[float]:
    a = sub.get("arm_angles_deg")
    if isinstance(a, Mapping):
        try:
            return [float(a[n]) for n in DOF_NAMES]
        except KeyError as e:
            raise InvalidInputError("arm_angles_deg", dict(a), f"the keys {', '.join(DOF_NAMES)}"
                                    ) from e
    if isinstance(a, Sequence) and len(a) == 4:
        return [float(v) for v in a]
    raise InvalidInputError("arm_angles_deg", a, f"a mapping with {', '.join(DOF_NAMES)}")


def _title(i: int, sub: Mapping) -> str:
    return f"Step {i + 1}: {sub['arm']} {SUBTASK_WORDS.get(sub['subtask'], sub['subtask'])}"


CSS = """
:root { color-scheme: light; }
body { font-family: "Atkinson Hyperlegible", Verdana, "DejaVu Sans", Arial, sans-serif;
  font-size: 1.3rem; line-height: 1.55; color: #111; background: #fff; margin: 0 auto;
  max-width: 58rem; padding: 1.5rem; }
h1 { font-size: 2.1rem; line-height: 1.2; margin: 0.4em 0; }
h2 { font-size: 1.7rem; margin-top: 1.6em; border-bottom: 3px solid #111; padding-bottom: 0.15em; }
h3 { font-size: 1.35rem; margin-top: 1.1em; }
p, li { max-width: 45em; }
.pose { font-size: 1.45rem; font-weight: bold; background: #fff6d6;
  border-left: 0.4rem solid #8a5a00; padding: 0.6em 0.8em; }
.safety { background: #ffe9e6; border-left: 0.4rem solid #a10000; padding: 0.5em 0.9em; }
.views { display: flex; flex-wrap: wrap; gap: 1rem; padding: 0; margin: 0; list-style: none; }
figure { margin: 0; flex: 1 1 16rem; }
img { width: 100%; height: auto; border: 1px solid #555; }
figcaption { font-size: 1.05rem; }
table { border-collapse: collapse; font-size: 1.05rem; }
th, td { border: 1px solid #555; padding: 0.2em 0.6em; text-align: left; }
a { color: #0645ad; }
a:focus, summary:focus { outline: 3px solid #111; }
.note { font-size: 1.05rem; }
@media print {
  body { font-size: 12pt; max-width: none; padding: 0; }
  h1 { font-size: 20pt; } h2 { font-size: 16pt; } .pose { font-size: 14pt; }
  section.step { break-before: page; }
  figure, .pose, .safety { break-inside: avoid; }
  a { color: #111; text-decoration: none; }
  details { display: block; } details > * { display: block; }
}
"""


def _pictures_html(i: int, sub: Mapping, names: Sequence[str], out_dir: Path,
                   pose_words: str) -> str:
    shown, combined = [], None
    for name in names:
        stem = Path(name).stem
        view = stem.rsplit("_", 1)[-1]
        if not (out_dir / name).is_file():
            continue
        if view == "views":
            combined = name
        else:
            shown.append((view, name))
    if not shown:
        return '<p class="note">No pictures for this step.</p>'
    arm = sub["arm"]
    holder = ("at your hand" if sub["subtask"] in ("forearm", "whole_arm")
              else "at your elbow")
    where = robot_place(sub)
    items = []
    for view, name in shown:
        label = VIEW_WORDS.get(view, view.capitalize())
        alt = (f"{label} of {_title(i, sub).lower()}: you sit in the wheelchair with your "
               f"{arm} arm, drawn in orange, in the pose to hold. {pose_words} The grey "
               f"robot stands {where}. It holds the sleeve (green) {holder}; the blue "
               "line is the path the sleeve will follow.")
        items.append(f'<li><figure><img src="{html.escape(name, quote=True)}" '
                     f'alt="{html.escape(alt, quote=True)}">'
                     f"<figcaption>{html.escape(label)}</figcaption></figure></li>")
    out = f'<ul class="views">{"".join(items)}</ul>'
    if combined:
        out += (f'<p class="note"><a href="{html.escape(combined, quote=True)}">The three '
                "views in one picture</a> (for printing).</p>")
    return out


def _numbers_html(sub: Mapping, q: Sequence[float]) -> str:
    qty = pose_quantities(q, sub["arm"])

    def fmt(v) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "–"
        return f"{round(float(v)) + 0:.0f}°"  # + 0: no "-0°"

    rows = [("Upper arm above horizontal", fmt(qty["upper_arm_elevation_deg"])),
            ("Upper arm from straight ahead (toward the left +)",
             fmt(qty["upper_arm_azimuth_deg"])),
            ("Forearm above horizontal", fmt(qty["forearm_elevation_deg"])),
            ("Elbow bend", fmt(qty["elbow_deg"]))]
    rows += [(f"Model angle {n}", f"{v:.1f}°") for n, v in zip(DOF_NAMES, q, strict=True)]
    body = "".join(f"<tr><th scope=\"row\">{html.escape(a)}</th><td>{b}</td></tr>"
                   for a, b in rows)
    return ("<details><summary>Numbers for the caregiver</summary>"
            f"<table><caption class=\"note\">The {html.escape(sub['arm'])} arm's pose</caption>"
            f"{body}</table></details>")


def render_instructions(plan: Mapping, participant, pictures: Mapping[str, Sequence[str]],
                        out_dir: Path) -> str:
    """The page's HTML text (see :func:`write_instructions`)."""
    subs = plan.get("subtasks")
    if not isinstance(subs, Sequence) or not subs:
        raise InvalidInputError("plan.subtasks", subs, "a non-empty list of subtasks")
    name = getattr(participant, "name", None) or plan.get("participant", {}).get("name", "")
    steps = []
    order = []
    for i, sub in enumerate(subs):
        if sub.get("arm") not in SIDES:
            raise InvalidInputError(f"subtasks[{i}].arm", sub.get("arm"), choices=SIDES)
        if sub.get("subtask") not in SUBTASK_WORDS:
            raise InvalidInputError(f"subtasks[{i}].subtask", sub.get("subtask"),
                                    choices=tuple(SUBTASK_WORDS))
        q = _q(sub)
        words = describe_pose(sub["arm"], q)
        title = _title(i, sub)
        sid = f"step{i + 1}"
        order.append(f'<li><a href="#{sid}">{html.escape(title)}</a>: '
                     f"{html.escape(what_happens(sub['arm'], sub['subtask']))}</li>")
        pics = _pictures_html(i, sub, pictures.get(f"subtask{i + 1}", ()), out_dir, words)
        warn = ("" if sub.get("feasible", True) else
                '<p class="safety"><strong>Note:</strong> the planner did not find a '
                "configuration it expects to succeed for this step; ask the researcher "
                "before doing it.</p>")
        steps.append(
            f'<section class="step" id="{sid}" aria-labelledby="{sid}-h">'
            f'<h2 id="{sid}-h">{html.escape(title)}</h2>{warn}'
            f"<h3>What happens</h3><p>{html.escape(what_happens(sub['arm'], sub['subtask']))}"
            "</p><h3>The pose to hold</h3>"
            f'<p class="pose">{html.escape(words)}</p>'
            "<p>Hold this pose until the robot has finished this step and moved away. "
            "Then you can rest your arm. Your other arm can rest in your lap.</p>"
            f"<h3>Pictures</h3>{pics}{_numbers_html(sub, q)}</section>")
    who = f" for {html.escape(name)}" if name else ""
    first = subs[0]
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>Putting on a hospital gown with the robot{who}</title>
<style>{CSS}</style>
</head>
<body>
<main>
<h1>Putting on a hospital gown with the robot{who}</h1>
<section aria-labelledby="about-h">
<h2 id="about-h">What the robot will do</h2>
<p>You stay seated in your wheelchair. The robot holds the gown's sleeve and pulls it
onto your arm, one step at a time: there are {len(subs)} step{'s' if len(subs) != 1 else ''}.
Before each step, hold your arm in the pose described for that step (the pictures show
it: your arm is drawn in orange, the sleeve the robot holds in green, and the blue line
is the path of the sleeve). The robot moves the sleeve along your arm; you do not need
to push or pull.</p>
<div class="safety" role="note" aria-labelledby="safety-h">
<h3 id="safety-h">Safety</h3>
<ul>
<li>The robot stops by itself if it pushes on your arm with more than
{FORCE_STOP_N:g} newtons (about the weight of a 1 kg bag).</li>
<li>If anything hurts or feels wrong, say <strong>“stop”</strong>. The caregiver
presses the robot's stop button and the robot stops at once.</li>
<li>Try to keep your arm still while the robot moves. If you need to move it, say
“stop” first.</li>
<li>You can rest your arm between steps.</li>
</ul>
</div>
</section>
<section aria-labelledby="order-h">
<h2 id="order-h">The order of the steps</h2>
<ol>{''.join(order)}</ol>
<p>The first step starts with your {html.escape(first['arm'])} arm.</p>
</section>
{''.join(steps)}
<footer><p class="note">Made by taskcentric from the dressing plan
({html.escape(str(plan.get('format', '')))}; {html.escape(str(plan.get('command', '')))}).
The angles are rounded to 5°.</p></footer>
</main>
</body>
</html>
"""
    return page


def write_instructions(plan: dict, participant, pictures: dict[str, list[str]],
                       out_dir: Path) -> Path:
    """Write ``out_dir/instructions.html`` for the person (or a caregiver): the robot's
    actions and safety, the order of the steps, then per subtask what happens, the pose
    to hold in plain words (:func:`describe_pose`) and the pictures (``pictures`` as
    :func:`taskcentric.dressing.plan_views.render_plan_views` returns them, paths
    relative to ``out_dir``; missing files are left out). Returns the page's path.

    Raises:
        InvalidInputError: a plan without subtasks, or a subtask with a bad arm,
            subtask name or angles.
    """
    from taskcentric.fileio import atomic_write_text

    out_dir = Path(out_dir)
    text = render_instructions(plan, participant, pictures or {}, out_dir)
    path = out_dir / "instructions.html"
    atomic_write_text(path, text)
    return path
