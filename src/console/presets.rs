//! Named parameter sets: the shipped ones and the operator's own, so a set tuned in the pool
//! can be picked again in one click at the next dive. The shipped sets are built in code (they
//! follow the engine's defaults as they change); the operator's are kept with the console's
//! settings.

use std::collections::BTreeMap;

use crate::engine::Params;

/// The shipped presets: name, why, and the set.
pub fn shipped() -> [(&'static str, &'static str, Params); 2] {
    [
        (
            "default",
            "sonarwall's defaults: the set the scan-geometry sweeps (yaw rates, steps from \
             0.225° to 3.6°, Ping360 gradians, noise, dropouts) hold in the pool, the \
             octagonal well and the tunnel alike (README: defaults vs paper)",
            Params::default(),
        ),
        ("paper", "Simpson (2012) taken literally", Params::paper()),
    ]
}

/// The operator's presets, by name.
pub type UserPresets = BTreeMap<String, Params>;

/// Why a preset cannot be saved under a name.
pub fn check_name(name: &str) -> Result<&str, String> {
    let name = name.trim();
    if name.is_empty() {
        return Err("a preset needs a name".into());
    }
    if shipped().iter().any(|(n, _, _)| *n == name) {
        return Err(format!("\"{name}\" is a shipped preset; pick another name"));
    }
    Ok(name)
}

/// The set named `name`: a shipped one or one of `user`.
pub fn find(user: &UserPresets, name: &str) -> Option<Params> {
    shipped()
        .into_iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, _, p)| p)
        .or_else(|| user.get(name).cloned())
}

/// The name of the preset `p` equals, if any (shipped first).
pub fn name_of<'a>(user: &'a UserPresets, p: &Params) -> Option<&'a str> {
    if let Some((n, _, _)) = shipped().into_iter().find(|(_, _, q)| q == p) {
        return Some(n);
    }
    user.iter().find(|(_, q)| *q == p).map(|(n, _)| n.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_names_are_reserved_and_found() {
        let mut user = UserPresets::new();
        assert!(check_name("paper").is_err());
        assert!(check_name("  ").is_err());
        assert_eq!(check_name(" pool ").ok(), Some("pool"));
        let mut p = Params::default();
        p.filter.threshold = 90;
        user.insert("pool".into(), p.clone());
        assert_eq!(find(&user, "paper"), Some(Params::paper()));
        assert_eq!(find(&user, "pool"), Some(p.clone()));
        assert_eq!(find(&user, "none"), None);
        assert_eq!(name_of(&user, &p), Some("pool"));
        assert_eq!(name_of(&user, &Params::default()), Some("default"));
    }
}
