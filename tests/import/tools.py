"""Models from the tools people use (docs/api.md, Models), written by the tools themselves.

gymnasium writes the `P` tables of FrozenLake 4x4 and 8x8, slippery and not
(and a map with one more hole); stormpy builds MDPs and DTMCs from small
PRISM programs (a robot and human variants over the same variables, with
state valuations and choice labels) and writes them with
`stormpy.io.export_to_drn`, as doubles and as exact rationals. PRISM itself
is not installable here, so the PRISM explicit files (`.tra`, `.lab`,
`.sta`) are written from the same stormpy models following the PRISM
manual's description of the format; stormpy then reads the same transitions
back in Storm's explicit dialect, to check that they are the model's.

For each, `implicit-goals analyze` on the imported form must give the same
candidates, unachievable set, maximal sets, values and expected costs as on
the same model written in our tabular form by a converter here, from the
tool's own Python objects.

Usage: python tests/import/tools.py BINARY [--write-examples]
"""

import json
import math
import os
import subprocess
import sys
import tempfile

import gymnasium
from gymnasium.envs.toy_text.frozen_lake import MAPS
import stormpy
import stormpy.io
from stormpy.numbers.developer.gmp import Rational

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
BINARY = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.join(ROOT, "target/debug/implicit-goals")
COMPARED = ["status", "candidates", "unachievable", "maximal_sets", "expected_cost", "next_query", "outcome"]


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def analyze(robot, humans):
    with tempfile.TemporaryDirectory() as work:
        paths = []
        for name, value in (("robot", robot), ("humans", humans)):
            path = os.path.join(work, f"{name}.json")
            with open(path, "w") as f:
                json.dump(value, f)
            paths.append(path)
        done = subprocess.run([BINARY, "analyze", *paths], capture_output=True, text=True)
        check(done.returncode == 0, f"analyze failed: {done.stderr}")
        return json.loads(done.stdout)


def same(a, b, path=""):
    """Equal JSON, numbers within 1e-6 (a DRN double has ten digits)."""
    if isinstance(a, float) or isinstance(b, float):
        check(isinstance(a, (int, float)) and isinstance(b, (int, float))
              and math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9), f"{path}: {a} != {b}")
    elif isinstance(a, dict):
        check(isinstance(b, dict) and list(a) == list(b), f"{path}: keys {list(a)} != {list(b) if isinstance(b, dict) else b}")
        for key in a:
            same(a[key], b[key], f"{path}/{key}")
    elif isinstance(a, list):
        check(isinstance(b, list) and len(a) == len(b), f"{path}: {a} != {b}")
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}/{i}")
    else:
        check(a == b, f"{path}: {a!r} != {b!r}")


def compare(name, imported, tabular):
    got = analyze(*imported)
    expected = analyze(*tabular)
    for field in COMPARED:
        same(got[field], expected[field], f"{name}: {field}")
    check(got["candidates"] or got["status"] == "finished", name)
    print(f"{name}: {len(got['candidates'])} candidates, {len(got['maximal_sets'])} maximal sets: ok")
    return got


# gymnasium ------------------------------------------------------------------

def frozen_lake(size, slippery, holes=()):
    desc = [list(row) for row in MAPS[size]]
    for r, c in holes:
        check(desc[r][c] == "F", "an extra hole goes on ice")
        desc[r][c] = "H"
    env = gymnasium.make("FrozenLake-v1", desc=["".join(row) for row in desc], is_slippery=slippery)
    return env.unwrapped.P


def gym_form(P, start=0, states=None):
    """`P` exactly as `json.dumps` writes it."""
    form = {"P": json.loads(json.dumps(P)), "start": start}
    if states is not None:
        form["states"] = states
    return {"gymnasium": form}


def gym_tabular(P, start=0, robot=True, states=None):
    """Our tabular form, from the `P` object itself."""
    ids = [s["id"] if isinstance(s, dict) else s for s in states] if states else [str(s) for s in sorted(P)]
    terminal = {nxt for acts in P.values() for entries in acts.values() for (_, nxt, _, done) in entries if done}
    goals = sorted({nxt for acts in P.values() for entries in acts.values()
                    for (_, nxt, reward, done) in entries if done and reward > 0})
    transitions = []
    for s in sorted(P):
        if s in terminal:
            continue
        for a, entries in P[s].items():
            outcomes = {}
            for p, nxt, _, _ in entries:
                if p > 0:
                    outcomes[ids[nxt]] = outcomes.get(ids[nxt], 0.0) + p
            transitions.append({"from": ids[s], "action": str(a), "outcomes": outcomes})
    model = {"start": ids[start], "goals": [ids[g] for g in goals], "transitions": transitions}
    if robot:
        model["states"] = states if states else ids
    return model


def gymnasium_cases():
    # 4x4: one more hole below the start; 8x8: a row of holes with one gap.
    for size, holes in (("4x4", [(1, 0)]), ("8x8", [(1, c) for c in range(7)])):
        robot = frozen_lake(size, True)
        humans = [frozen_lake(size, False), frozen_lake(size, False, holes)]
        got = compare(f"gymnasium FrozenLake {size}",
                      (gym_form(robot), [gym_form(h) for h in humans]),
                      (gym_tabular(robot), [gym_tabular(h, robot=False) for h in humans]))
        check(got["candidates"], f"FrozenLake {size} has candidates")
    # Robot not slippery, humans slippery; states named by `states`.
    robot = frozen_lake("4x4", False)
    cells = [{"id": f"r{i // 4}c{i % 4}", "label": f"row {i // 4}, column {i % 4}"} for i in range(16)]
    human = frozen_lake("4x4", True)
    got = compare("gymnasium FrozenLake 4x4, slippery humans, named states",
                  (gym_form(robot, states=cells), [gym_form(human, states=[c["id"] for c in cells])]),
                  (gym_tabular(robot, states=cells), [gym_tabular(human, robot=False, states=cells)]))
    check(all(c["label"].startswith("row ") for c in got["candidates"]), "labels from `states`")


# stormpy --------------------------------------------------------------------

CORRIDOR = """
mdp
module corridor
  x : [0..4] init 0;
  y : [0..1] init 0;
  [east]  x<3 & {east} -> 0.9:(x'=x+1) + 0.1:(x'=x);
  [east]  x=3 -> 0.9:(x'=4)&(y'=0) + 0.1:(x'=x);
  [north] y=0 & x<4 & {north} -> (y'=1);
  [south] y=1 & x<4 & {south} -> (y'=0);
  [] x=4 -> true;
endmodule
label "goal" = x=4;
label "top" = y=1;
label "finish" = x=4;
"""

CHAIN = """
dtmc
module chain
  s : [0..4] init 0;
  [] s=0 -> 0.5:(s'=1) + 0.5:(s'={second});
  [] s=1 -> (s'=3);
  [] s=2 -> 0.25:(s'=3) + 0.75:(s'=0);
  [] s=3 -> (s'=4);
  [] s=4 -> true;
endmodule
label "goal" = s=4;
"""


def build(source, exact=False):
    with tempfile.NamedTemporaryFile("w", suffix=".prism", delete=False) as f:
        f.write(source)
    try:
        program = stormpy.io.parse_prism_program(f.name)
    finally:
        os.unlink(f.name)
    options = stormpy.BuilderOptions()
    options.set_build_state_valuations()
    options.set_build_choice_labels()
    options.set_build_all_labels()
    if exact:
        return stormpy.build_model[Rational](program, options=options)
    return stormpy.build_model(program, options=options)


def drn_form(model, goal_label=None):
    with tempfile.TemporaryDirectory() as work:
        path = os.path.join(work, "model.drn")
        stormpy.io.export_to_drn(model, path)
        with open(path) as f:
            form = {"drn": f.read()}
    if goal_label:
        form["goal_label"] = goal_label
    return form


def state_id(model, s):
    return " ".join(model.state_valuations.to_string(s)[1:-1].split())


def valuation(model, s):
    """A state's variables and values, as a dict."""
    return json.loads(str(model.state_valuations.to_json(s)))


def prism_id(model, s):
    """The state as a `.sta` line writes it: `(0,1)`, variables by name."""
    values = valuation(model, s)
    return "(" + ",".join(str(values[k]) for k in sorted(values)) + ")"


def storm_tabular(model, robot=True, goal_label="goal", name=state_id):
    """Our tabular form, from the stormpy model's own objects."""
    is_dtmc = model.model_type.name == "DTMC"
    ids = [name(model, s) for s in range(model.nr_states)]
    goals = [ids[s] for s in range(model.nr_states) if goal_label in model.labeling.get_labels_of_state(s)]
    transitions = []
    for state in model.states:
        if ids[state.id] in goals:
            continue
        for k, action in enumerate(state.actions):
            if is_dtmc:
                name = "step"
            else:
                labels = model.choice_labeling.get_labels_of_choice(model.get_choice_index(state.id, k))
                name = sorted(labels)[0] if labels else str(k)
            outcomes = {}
            for entry in action.transitions:
                outcomes[ids[entry.column]] = outcomes.get(ids[entry.column], 0.0) + float(entry.value)
            transitions.append({"from": ids[state.id], "action": name, "outcomes": outcomes})
    (start,) = list(model.initial_states)
    result = {"start": ids[start], "goals": goals, "transitions": transitions}
    if robot:
        result["states"] = ids
    return result


def prism_form(model, goal_label="goal"):
    """PRISM's explicit files (PRISM manual, "Explicit model files"), from the model."""
    is_dtmc = model.model_type.name == "DTMC"
    lines = []
    for state in model.states:
        for k, action in enumerate(state.actions):
            label = ""
            if not is_dtmc:
                labels = model.choice_labeling.get_labels_of_choice(model.get_choice_index(state.id, k))
                label = f" {sorted(labels)[0]}" if labels else ""
            for entry in action.transitions:
                p = repr(float(entry.value))
                lines.append(f"{state.id} {entry.column} {p}" if is_dtmc else f"{state.id} {k} {entry.column} {p}{label}")
    header = f"{model.nr_states} {len(lines)}" if is_dtmc else f"{model.nr_states} {model.nr_choices} {len(lines)}"
    tra = "\n".join([header, *lines]) + "\n"
    names = ["init", "deadlock"] + sorted(l for l in model.labeling.get_labels() if l not in ("init", "deadlock"))
    lab_lines = [" ".join(f'{i}="{n}"' for i, n in enumerate(names))]
    for s in range(model.nr_states):
        own = model.labeling.get_labels_of_state(s)
        if own:
            lab_lines.append(f"{s}: " + " ".join(str(names.index(n)) for n in names if n in own))
    sta_lines = ["(" + ",".join(sorted(valuation(model, 0))) + ")"]
    sta_lines += [f"{s}:{prism_id(model, s)}" for s in range(model.nr_states)]
    form = {"prism": {"tra": tra, "lab": "\n".join(lab_lines) + "\n", "sta": "\n".join(sta_lines) + "\n"}}
    if goal_label != "goal":
        form["goal_label"] = goal_label
    check_with_storm(model, tra, names, lab_lines, is_dtmc)
    return form


def check_with_storm(model, tra, names, lab_lines, is_dtmc):
    """stormpy reads the same transition lines back (in its own dialect: a
    model-type line for the header, #DECLARATION labels) to the same model."""
    with tempfile.TemporaryDirectory() as work:
        tra_path, lab_path = os.path.join(work, "m.tra"), os.path.join(work, "m.lab")
        body = tra.split("\n", 1)[1]
        with open(tra_path, "w") as f:
            f.write(("dtmc\n" if is_dtmc else "mdp\n") + "\n".join(
                " ".join(line.split()[:3 if is_dtmc else 4]) for line in body.splitlines()) + "\n")
        with open(lab_path, "w") as f:
            f.write("#DECLARATION\n" + " ".join(names) + "\n#END\n")
            for line in lab_lines[1:]:
                s, rest = line.split(":")
                f.write(s + " " + " ".join(names[int(i)] for i in rest.split()) + "\n")
        back = stormpy.build_model_from_explicit(tra_path, lab_path)
    check(back.nr_states == model.nr_states and back.nr_transitions == model.nr_transitions,
          "stormpy reads the .tra lines back to the same model")


def storm_cases():
    robot = build(CORRIDOR.format(east="true", north="true", south="false"))
    humans = [build(CORRIDOR.format(east="true", north="false", south="true")),       # the top row is closed
              build(CORRIDOR.format(east="!(x=1 & y=0)", north="true", south="true"))]  # only the top row passes x=1
    check(humans[0].nr_states < robot.nr_states, "a human model with fewer states")
    tabular = (storm_tabular(robot), [storm_tabular(h, robot=False) for h in humans])
    compare("stormpy DRN corridor MDP", (drn_form(robot), [drn_form(h) for h in humans]), tabular)
    exact = (drn_form(build(CORRIDOR.format(east="true", north="true", south="false"), exact=True)),
             [drn_form(build(CORRIDOR.format(east="true", north="false", south="true"), exact=True)),
              drn_form(build(CORRIDOR.format(east="!(x=1 & y=0)", north="true", south="true"), exact=True))])
    check("@value_type: rational" in exact[0]["drn"], "an exact export")
    compare("stormpy DRN corridor MDP, exact rationals", exact, tabular)
    compare("PRISM explicit corridor MDP", (prism_form(robot), [prism_form(h) for h in humans]),
            (storm_tabular(robot, name=prism_id), [storm_tabular(h, robot=False, name=prism_id) for h in humans]))
    # A goal label of one's own.
    compare("stormpy DRN corridor MDP, goal_label", (drn_form(robot, "finish"), [drn_form(h, "finish") for h in humans]),
            (storm_tabular(robot, goal_label="finish"), [storm_tabular(h, robot=False, goal_label="finish") for h in humans]))

    chain = build(CHAIN.format(second="2"))
    variant = build(CHAIN.format(second="1"))
    compare("stormpy DRN chain DTMC", (drn_form(chain), [drn_form(variant)]),
            (storm_tabular(chain), [storm_tabular(variant, robot=False)]))
    compare("PRISM explicit chain DTMC", (prism_form(chain), [prism_form(variant)]),
            (storm_tabular(chain, name=prism_id), [storm_tabular(variant, robot=False, name=prism_id)]))
    return robot, humans


# examples -------------------------------------------------------------------

def examples():
    """examples/frozenlake and examples/drn, as the tools write them."""
    robot = gym_form(frozen_lake("4x4", True))
    robot["name"] = "slippery FrozenLake 4x4"
    plain = gym_form(frozen_lake("4x4", False))
    plain["name"] = "the ice does not slip"
    hole = gym_form(frozen_lake("4x4", False, [(1, 0)]))
    hole["name"] = "the ice does not slip, and there is a hole below the start"
    corridor = build(CORRIDOR.format(east="true", north="true", south="false"))
    closed = drn_form(build(CORRIDOR.format(east="true", north="false", south="true")))
    closed["name"] = "the top row is closed"
    narrow = drn_form(build(CORRIDOR.format(east="!(x=1 & y=0)", north="true", south="true")))
    narrow["name"] = "only the top row passes x=1, and one can step down again"
    return {
        "frozenlake/robot.json": robot,
        "frozenlake/humans.json": [plain, hole],
        "drn/robot.json": drn_form(corridor),
        "drn/humans.json": [closed, narrow],
    }


def check_examples(write):
    for path, value in examples().items():
        full = os.path.join(ROOT, "examples", path)
        text = json.dumps(value, indent=1) + "\n"
        if write:
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w") as f:
                f.write(text)
        else:
            with open(full) as f:
                check(f.read() == text, f"examples/{path} is what the tool writes (rerun with --write-examples)")
    print("examples/frozenlake and examples/drn are what the tools write: ok")


def main():
    check_examples("--write-examples" in sys.argv)
    gymnasium_cases()
    storm_cases()


if __name__ == "__main__":
    main()
