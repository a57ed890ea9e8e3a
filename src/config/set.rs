//! Overrides `KEY=VALUE`: set any config key by its dotted path to a TOML value.
//! Arrays of tables are indexed from 0 or by the `name` of an entry
//! (`cables.0.radius`, `cables.P1.radius`).

/// Splits `KEY=VALUE` and parses VALUE as TOML (`0.05`, `[1, 2, 3]`, `"log"`); a VALUE
/// that is not TOML is taken as a bare string, so `cable.model=log` works unquoted.
pub fn parse_set(s: &str) -> crate::Result<(String, toml::Value)> {
    let Some((key, value)) = s.split_once('=') else {
        return Err(crate::Error::option(
            "set",
            s,
            "expected KEY=VALUE, for example grid.step=0.05",
        ));
    };
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|k| k.is_empty()) {
        return Err(crate::Error::option(
            "set",
            s,
            "the key must be a dotted path such as cable.tension_max",
        ));
    }
    let value = value.trim();
    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    Ok((key.to_string(), parsed))
}

/// Sets `key` in `table`; intermediate tables are created (an unknown key then fails
/// validation, naming it).
pub fn apply(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let segs: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for (i, seg) in segs.iter().enumerate() {
        let last = i + 1 == segs.len();
        let prefix = segs[..=i].join(".");
        if last {
            cur.insert(seg.to_string(), value);
            return Ok(());
        }
        let next = cur
            .entry(seg.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match next {
            toml::Value::Table(t) => t,
            toml::Value::Array(a) => {
                let sel = segs[i + 1];
                let idx = match sel.parse::<usize>() {
                    Ok(k) if k < a.len() => k,
                    Ok(k) => {
                        return Err(format!("`{prefix}` has {} entries, no index {k}", a.len()))
                    }
                    Err(_) => a
                        .iter()
                        .position(|e| e.get("name").and_then(|n| n.as_str()) == Some(sel))
                        .ok_or_else(|| format!("`{prefix}` has no entry named \"{sel}\""))?,
                };
                if i + 2 == segs.len() {
                    return Err(format!("`{key}` names a whole entry; set one of its keys"));
                }
                match &mut a[idx] {
                    toml::Value::Table(t) => {
                        // Skip the index segment.
                        return apply(t, &segs[i + 2..].join("."), value);
                    }
                    _ => return Err(format!("`{prefix}.{sel}` is not a table")),
                }
            }
            _ => return Err(format!("`{prefix}` is a value, not a table")),
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_values() {
        assert_eq!(
            parse_set("grid.step=0.05").unwrap().1,
            toml::Value::Float(0.05)
        );
        assert_eq!(
            parse_set("cable.model=log").unwrap().1,
            toml::Value::String("log".into())
        );
        assert!(matches!(
            parse_set("a.b=[1, 2, 3]").unwrap().1,
            toml::Value::Array(_)
        ));
        assert!(parse_set("nokey").is_err());
        assert!(parse_set("a..b=1").is_err());
    }

    #[test]
    fn sets_nested_and_array_keys() {
        let mut t: toml::Table = toml::from_str(
            "[grid]\nstep = 0.1\n[[cables]]\nname = \"P1\"\n[[cables]]\nname = \"P2\"\n",
        )
        .unwrap();
        apply(&mut t, "grid.step", toml::Value::Float(0.05)).unwrap();
        assert_eq!(t["grid"]["step"].as_float(), Some(0.05));
        apply(&mut t, "cables.1.radius", toml::Value::Float(0.02)).unwrap();
        assert_eq!(t["cables"][1]["radius"].as_float(), Some(0.02));
        apply(&mut t, "cables.P1.radius", toml::Value::Float(0.03)).unwrap();
        assert_eq!(t["cables"][0]["radius"].as_float(), Some(0.03));
        assert!(apply(&mut t, "cables.P9.radius", toml::Value::Float(0.0)).is_err());
        assert!(apply(&mut t, "cables.5.radius", toml::Value::Float(0.0)).is_err());
        assert!(apply(&mut t, "grid.step.x", toml::Value::Float(0.0)).is_err());
    }
}
