//! Dotted-key edits of a mission's TOML table: `airframe.mass_kg`,
//! `wind.velocity_ned[1]`, `phases[3].airspeed_m_s`. Edits go through the
//! text form of the mission, so the mission loader checks every edited
//! value exactly as it checks a hand-written file.

use std::fmt;

/// Why a key path does not parse or does not apply to a mission table.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    /// Not `name(.name)*` with optional `[i]`s.
    #[error(
        "`{text}` is not a dotted key path (like `airframe.mass_kg` or `phases[3].airspeed_m_s`)"
    )]
    NotAPath {
        /// The text given.
        text: String,
    },
    /// An index that is not `[n]`.
    #[error("`{text}`: array indices are written `[0]`, `[1]`, …")]
    BadIndex {
        /// The text given.
        text: String,
    },
    /// An element of an array the mission does not have.
    #[error(
        "`{array}` is not in the mission, so `{path}` has no element to change: \
         give the whole array in [set] (e.g. \"{array}\" = [0.0, 0.0, 0.0])"
    )]
    NoArray {
        /// The missing array's path.
        array: String,
        /// The whole path edited.
        path: String,
    },
    /// An index past the end of an array.
    #[error("`{array}` has {len} element(s): there is no `{array}[{index}]`")]
    OutOfRange {
        /// The array's path.
        array: String,
        /// Its length.
        len: usize,
        /// The index asked for.
        index: usize,
    },
    /// A step through a value that is not a table or an array.
    #[error("`{path}` is {found}, not {wanted}")]
    WrongType {
        /// The value's path.
        path: String,
        /// What it is ("a float").
        found: String,
        /// "a table" or "an array".
        wanted: &'static str,
    },
}

/// One step of a dotted path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A parsed key path, e.g. `phases[3].airspeed_m_s`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyPath {
    /// The path as written.
    pub text: String,
    /// Its steps.
    pub segs: Vec<Seg>,
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl KeyPath {
    /// Parses `name(.name)*` where each name may be followed by `[i]`s.
    pub fn parse(text: &str) -> Result<KeyPath, EditError> {
        let mut segs = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(EditError::NotAPath {
                    text: text.to_string(),
                });
            }
            segs.push(Seg::Key(name.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']').filter(|_| rest.starts_with('['));
                let idx = close.and_then(|c| rest[1..c].parse::<usize>().ok().map(|i| (i, c)));
                let Some((i, c)) = idx else {
                    return Err(EditError::BadIndex {
                        text: text.to_string(),
                    });
                };
                segs.push(Seg::Index(i));
                rest = &rest[c + 1..];
            }
        }
        Ok(KeyPath {
            text: text.to_string(),
            segs,
        })
    }

    /// Sets the value at this path: missing tables are created (an
    /// override table such as `[controller.vtol.x]` need not exist), but
    /// an array element must exist (nothing can guess the other elements).
    pub fn set(&self, table: &mut toml::Table, value: toml::Value) -> Result<(), EditError> {
        let (last, init) = self.segs.split_last().expect("a path has a segment");
        let mut cur = Slot::Table(table);
        let mut done = String::new();
        for (i, seg) in init.iter().enumerate() {
            let next_is_index = matches!(self.segs[i + 1], Seg::Index(_));
            cur = cur.descend(seg, next_is_index, &done, &self.text)?;
            push_seg(&mut done, seg);
        }
        match (cur, last) {
            (Slot::Table(t), Seg::Key(k)) => {
                t.insert(k.clone(), value);
            }
            (Slot::Array(a), Seg::Index(i)) => {
                let n = a.len();
                let e = a.get_mut(*i).ok_or_else(|| out_of_range(&done, n, *i))?;
                *e = value;
            }
            _ => unreachable!("descend returns the slot the next segment needs"),
        }
        Ok(())
    }

    /// The value at this path, if the table has one.
    pub fn get<'a>(&self, table: &'a toml::Table) -> Option<&'a toml::Value> {
        let mut it = self.segs.iter();
        let Some(Seg::Key(k)) = it.next() else {
            return None;
        };
        let mut v = table.get(k)?;
        for seg in it {
            v = match (seg, v) {
                (Seg::Key(k), toml::Value::Table(t)) => t.get(k)?,
                (Seg::Index(i), toml::Value::Array(a)) => a.get(*i)?,
                _ => return None,
            };
        }
        Some(v)
    }
}

enum Slot<'a> {
    Table(&'a mut toml::Table),
    Array(&'a mut Vec<toml::Value>),
}

impl<'a> Slot<'a> {
    fn descend(
        self,
        seg: &Seg,
        want_array: bool,
        done: &str,
        full: &str,
    ) -> Result<Slot<'a>, EditError> {
        let mut here = done.to_string();
        push_seg(&mut here, seg);
        let v: &'a mut toml::Value = match (self, seg) {
            (Slot::Table(t), Seg::Key(k)) => {
                if want_array {
                    t.get_mut(k).ok_or_else(|| EditError::NoArray {
                        array: here.clone(),
                        path: full.to_string(),
                    })?
                } else {
                    t.entry(k.clone())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                }
            }
            (Slot::Array(a), Seg::Index(i)) => {
                let n = a.len();
                a.get_mut(*i).ok_or_else(|| out_of_range(done, n, *i))?
            }
            (Slot::Table(_), Seg::Index(_)) => unreachable!("an index follows a key"),
            (Slot::Array(_), Seg::Key(_)) => unreachable!("a key follows an element"),
        };
        let fits = matches!(
            (&*v, want_array),
            (toml::Value::Table(_), false) | (toml::Value::Array(_), true)
        );
        if !fits {
            return Err(EditError::WrongType {
                path: here,
                found: format!("{} {}", article(v.type_str()), v.type_str()),
                wanted: if want_array { "an array" } else { "a table" },
            });
        }
        match v {
            toml::Value::Table(t) => Ok(Slot::Table(t)),
            toml::Value::Array(a) => Ok(Slot::Array(a)),
            _ => unreachable!("checked above"),
        }
    }
}

fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

fn push_seg(s: &mut String, seg: &Seg) {
    match seg {
        Seg::Key(k) => {
            if !s.is_empty() {
                s.push('.');
            }
            s.push_str(k);
        }
        Seg::Index(i) => s.push_str(&format!("[{i}]")),
    }
}

fn out_of_range(array: &str, len: usize, index: usize) -> EditError {
    EditError::OutOfRange {
        array: array.to_string(),
        len,
        index,
    }
}

/// A flight's label (`key=value`) as one entity path part: characters
/// that would split or escape it (`/`, spaces, quotes, brackets) become
/// `_`. The compare command keeps labels distinct under it; the logger
/// files each flight under it.
pub fn label_part(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=-+,".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(src: &str) -> toml::Table {
        src.parse().unwrap()
    }

    #[test]
    fn edits_keys_elements_and_new_tables() {
        let mut t = table(
            "[airframe]\nmass_kg = 1.0\n[wind]\nvelocity_ned = [0.0, 0.0, 0.0]\n\
             [[phases]]\nkind = \"takeoff\"\n[[phases]]\nkind = \"vtol\"\n\
             waypoints = [{ position_ned = [1.0, 2.0, 3.0] }]\n",
        );
        let set = |t: &mut toml::Table, k: &str, v: f64| {
            KeyPath::parse(k).unwrap().set(t, toml::Value::Float(v))
        };
        set(&mut t, "airframe.mass_kg", 1.5).unwrap();
        set(&mut t, "wind.velocity_ned[1]", 2.0).unwrap();
        set(&mut t, "phases[1].speed_m_s", 3.0).unwrap();
        set(&mut t, "phases[1].waypoints[0].position_ned[2]", -9.0).unwrap();
        set(&mut t, "controller.vtol.x.kc", -0.3).unwrap();
        let get = |t: &toml::Table, k: &str| KeyPath::parse(k).unwrap().get(t).cloned();
        assert_eq!(get(&t, "airframe.mass_kg"), Some(toml::Value::Float(1.5)));
        assert_eq!(
            get(&t, "wind.velocity_ned[1]"),
            Some(toml::Value::Float(2.0))
        );
        assert_eq!(
            get(&t, "wind.velocity_ned[0]"),
            Some(toml::Value::Float(0.0))
        );
        assert_eq!(
            get(&t, "phases[1].speed_m_s"),
            Some(toml::Value::Float(3.0))
        );
        assert_eq!(
            get(&t, "phases[1].waypoints[0].position_ned[2]"),
            Some(toml::Value::Float(-9.0))
        );
        assert_eq!(
            get(&t, "controller.vtol.x.kc"),
            Some(toml::Value::Float(-0.3))
        );
    }

    #[test]
    fn bad_paths_say_why() {
        let mut t = table("[[phases]]\nkind = \"takeoff\"\nname = \"a\"\n");
        let err = |k: &str| {
            KeyPath::parse(k)
                .and_then(|p| p.set(&mut t.clone(), toml::Value::Float(1.0)))
                .unwrap_err()
                .to_string()
        };
        assert!(err("phases[3].altitude_m").contains("`phases` has 1 element(s)"));
        assert!(err("wind.velocity_ned[1]").contains("`wind.velocity_ned` is not in the mission"));
        assert!(err("phases[0].name.x").contains("`phases[0].name` is a string, not a table"));
        assert!(err("phases[x]").contains("array indices"));
        assert!(err("a..b").contains("not a dotted key path"));
        assert!(KeyPath::parse("phases[0].altitude_m")
            .unwrap()
            .set(&mut t, toml::Value::Float(1.0))
            .is_ok());
    }
}
