//! Bad unicycle keys: `swarmfind run` and `check` exit 2 and name the file,
//! line, column and field.

use crate::rejects;

const BASE: &str = "duration = 1.0\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n";

#[test]
fn bad_unicycle_keys_are_located() {
    let two = |robot: &str, table: &str| {
        format!("{BASE}{table}[[robots]]\nposition = [0.0, 0.0]\n{robot}[[robots]]\nposition = [10.0, 0.0]\n")
    };
    // lines 1-4 are BASE; the first robot's keys start at line 7
    let uni = "model = \"unicycle\"\n";
    rejects(
        "handle",
        &two(&format!("{uni}handle = 0.0\n"), ""),
        8,
        10,
        "robots[0].handle",
        "must be positive",
    );
    rejects(
        "inertia",
        &two(&format!("{uni}inertia = -1.0\n"), ""),
        8,
        11,
        "robots[0].inertia",
        "must be positive",
    );
    rejects(
        "heading",
        &two(&format!("{uni}heading = nan\n"), ""),
        8,
        11,
        "robots[0].heading",
        "finite",
    );
    rejects(
        "point-handle",
        &two("handle = 0.5\n", ""),
        7,
        10,
        "robots[0].handle",
        "is a key of a unicycle robot",
    );
    rejects(
        "robot-heading",
        &two("", "[robot]\nheading = 0.5\n"),
        6,
        11,
        "robot.heading",
        "every robot is a point mass",
    );
    rejects(
        "model",
        &two("model = \"tank\"\n", ""),
        7,
        9,
        "robots[0].model",
        "allowed: point, unicycle",
    );
    rejects(
        "sideways",
        &two(&format!("{uni}velocity = [0.0, 1.0]\n"), ""),
        8,
        12,
        "robots[0].velocity",
        "cannot move sideways",
    );
    rejects(
        "max-torque",
        &format!("{}[actuation]\nmax_torque = 0.0\n", two(uni, "")),
        11,
        14,
        "actuation.max_torque",
        "positive finite",
    );
    // `remove`/`add` events are refused beside unicycles (line 12 is the event kind).
    rejects(
        "unicycle-remove",
        &format!("{}[[events]]\nt = 0.5\nkind = \"remove\"\nrobot = 1\n", two(uni, "")),
        12,
        8,
        "events[0].kind",
        "not supported in a scenario with unicycle robots",
    );
}
