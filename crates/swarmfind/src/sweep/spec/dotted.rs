//! Dotted keys into a scenario's TOML: `params.link.k3` or `robots[2].position`, parsed
//! into segments and set in a TOML table, creating missing tables on the way.

use toml::Value;

/// One step of a grid key's path into the scenario.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Seg {
    /// A table key.
    Key(String),
    /// An index into an array (`robots[2]`).
    Index(usize),
}

/// Splits `params.link.k3` or `robots[2].position` into segments.
pub(crate) fn parse_key(key: &str) -> std::result::Result<Vec<Seg>, String> {
    let mut segs = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return Err(format!(
                "`{key}` is not a dotted path of scenario keys (an empty name), e.g. `params.link.k3` or `robots[0].position`"
            ));
        }
        segs.push(Seg::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').filter(|_| rest.starts_with('['));
            let index = close.and_then(|c| rest[1..c].parse::<usize>().ok());
            match (close, index) {
                (Some(c), Some(i)) => {
                    segs.push(Seg::Index(i));
                    rest = &rest[c + 1..];
                }
                _ => {
                    return Err(format!(
                        "`{key}`: `{part}` is not `name` or `name[index]` (index a whole number from 0)"
                    ));
                }
            }
        }
    }
    Ok(segs)
}

/// The path as the scenario loader names fields: `a.b[2].c`.
pub(crate) fn path_string(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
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
    s
}

/// Sets the value at `path` in `table`, creating missing intermediate tables.
pub(crate) fn set_path(table: &mut toml::Table, path: &[Seg], value: Value) -> std::result::Result<(), String> {
    let Some((Seg::Key(first), rest)) = path.split_first() else {
        return Err("a grid key must start with a name".into());
    };
    if rest.is_empty() {
        table.insert(first.clone(), value);
        return Ok(());
    }
    let next = table
        .entry(first.clone())
        .or_insert_with(|| Value::Table(toml::Table::new()));
    set_in_value(next, first, rest, value)
}

/// The value at `path` in `table`, if the table holds it.
pub(crate) fn get_path<'t>(table: &'t toml::Table, path: &[Seg]) -> Option<&'t Value> {
    let (Seg::Key(first), rest) = path.split_first()? else {
        return None;
    };
    let mut cur = table.get(first)?;
    for seg in rest {
        cur = match (seg, cur) {
            (Seg::Key(k), Value::Table(t)) => t.get(k)?,
            (Seg::Index(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn set_in_value(cur: &mut Value, at: &str, path: &[Seg], value: Value) -> std::result::Result<(), String> {
    match (&path[0], cur) {
        (Seg::Key(_), Value::Table(t)) => set_path(t, path, value),
        (Seg::Index(i), Value::Array(a)) => {
            let len = a.len();
            let here = format!("{at}[{i}]");
            let slot = a
                .get_mut(*i)
                .ok_or_else(|| format!("`{at}` has {len} entries in the base scenario; there is no `{here}`"))?;
            if path.len() == 1 {
                *slot = value;
                Ok(())
            } else {
                set_in_value(slot, &here, &path[1..], value)
            }
        }
        (Seg::Key(k), other) => Err(format!(
            "`{at}` is {} in the base scenario, not a table, so it has no key `{k}`",
            kind_of(other)
        )),
        (Seg::Index(i), other) => Err(format!(
            "`{at}` is {} in the base scenario, not an array, so it has no entry [{i}]",
            kind_of(other)
        )),
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// The value at a dotted key of the sweep file's `[grid]`, following nested tables
/// and quoted keys alike (`"a.b" = [...]` or `a.b = [...]`).
pub(super) fn lookup<'t>(root: &'t toml::Table, name: &str) -> Option<&'t Vec<Value>> {
    fn walk<'t>(t: &'t toml::Table, name: &str) -> Option<&'t Vec<Value>> {
        if let Some(Value::Array(a)) = t.get(name) {
            return Some(a);
        }
        for (k, v) in t {
            if let Value::Table(sub) = v
                && let Some(rest) = name.strip_prefix(k.as_str()).and_then(|r| r.strip_prefix('.'))
                && let Some(a) = walk(sub, rest)
            {
                return Some(a);
            }
        }
        None
    }
    walk(root.get("grid")?.as_table()?, name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_into_paths() {
        assert_eq!(
            parse_key("robots[2].position").unwrap(),
            vec![Seg::Key("robots".into()), Seg::Index(2), Seg::Key("position".into())]
        );
        assert_eq!(path_string(&parse_key("params.link.k3").unwrap()), "params.link.k3");
        assert!(parse_key("params..k3").is_err());
        assert!(parse_key("robots[x]").is_err());
        assert!(parse_key("robots[1").is_err());
    }

    #[test]
    fn set_path_creates_tables_and_refuses_non_tables() {
        let mut t: toml::Table = "duration = 10.0\n[[robots]]\nposition = [1.0, 2.0]\n".parse().unwrap();
        set_path(&mut t, &parse_key("params.link.k3").unwrap(), Value::Float(1.8)).unwrap();
        assert_eq!(t["params"]["link"]["k3"].as_float(), Some(1.8));
        set_path(
            &mut t,
            &parse_key("robots[0].position").unwrap(),
            Value::Array(vec![Value::Float(5.0), Value::Float(6.0)]),
        )
        .unwrap();
        assert_eq!(t["robots"][0]["position"][0].as_float(), Some(5.0));
        assert_eq!(
            get_path(&t, &parse_key("robots[0].position[1]").unwrap()),
            Some(&Value::Float(6.0))
        );
        assert_eq!(get_path(&t, &parse_key("robots[1].position").unwrap()), None);
        assert_eq!(get_path(&t, &parse_key("duration[0]").unwrap()), None);
        let e = set_path(&mut t, &parse_key("duration.x").unwrap(), Value::Float(1.0)).unwrap_err();
        assert!(e.contains("`duration` is a float"), "{e}");
        let e = set_path(&mut t, &parse_key("robots[3].position").unwrap(), Value::Float(1.0)).unwrap_err();
        assert!(e.contains("has 1 entries"), "{e}");
    }
}
