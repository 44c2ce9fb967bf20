//! Mission text: the pieces tests build missions from, edits of shipped
//! missions, and the located error a bad one must give.

use vskye_core::mission::Mission;

/// `[initial]`: hovering at `z` m (NED, negative up) over the origin.
pub fn hover_at(z: f64) -> String {
    format!("[initial]\nkind = \"hover\"\nposition_ned = [0.0, 0.0, {z:?}]\n")
}

/// A `setpoints` phase of `duration` s with one step at t = 0 to `p_ned`.
pub fn step_to(duration: f64, p_ned: [f64; 3]) -> String {
    let [x, y, z] = p_ned;
    format!(
        "[[phases]]\nkind = \"setpoints\"\nduration_s = {duration}\n\
         steps = [{{ t_s = 0.0, position_ned = [{x:?}, {y:?}, {z:?}] }}]\n"
    )
}

/// A `setpoints` phase holding the point above the origin at `z`.
pub fn hold(duration: f64, z: f64) -> String {
    step_to(duration, [0.0, 0.0, z])
}

/// `src` with each `(from, to)` replaced, every `from` checked to be there
/// (an edit of a shipped mission must not silently miss).
pub fn edit(src: &str, edits: &[(&str, &str)]) -> String {
    let mut s = src.to_string();
    for (from, to) in edits {
        assert!(s.contains(from), "`{from}` is not in the mission any more");
        s = s.replace(from, to);
    }
    s
}

/// Asserts `src` (as `bad.toml`) is refused at `loc` ("line:col") with a
/// message holding every one of `needles`; the message.
pub fn assert_refused(what: &str, src: &str, loc: &str, needles: &[&str]) -> String {
    let err = match Mission::from_toml(src, "bad.toml", None) {
        Ok(_) => panic!("{what}: accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.starts_with(&format!("bad.toml:{loc}: ")),
        "{what}: expected bad.toml:{loc}, got: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{what}: `{n}` missing from: {err}");
    }
    err
}
