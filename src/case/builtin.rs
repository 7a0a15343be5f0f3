//! The built-in cases: each TOML file of `assets/cases/`, by name.

/// Built-in cases, usable by name.
pub const BUILTIN: &[(&str, &str)] = &[
    ("en50318", include_str!("../../assets/cases/en50318.toml")),
    (
        "zhou-zhang-2011",
        include_str!("../../assets/cases/zhou-zhang-2011.toml"),
    ),
    (
        "benchmark-55m",
        include_str!("../../assets/cases/benchmark-55m.toml"),
    ),
    (
        "cn-simple-irregular",
        include_str!("../../assets/cases/cn-simple-irregular.toml"),
    ),
    ("system25", include_str!("../../assets/cases/system25.toml")),
    (
        "system25-unstitched",
        include_str!("../../assets/cases/system25-unstitched.toml"),
    ),
    (
        "en50318-overlaps",
        include_str!("../../assets/cases/en50318-overlaps.toml"),
    ),
    (
        "system25-overlaps",
        include_str!("../../assets/cases/system25-overlaps.toml"),
    ),
];
