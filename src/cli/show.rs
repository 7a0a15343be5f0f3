//! `pantocat cases` and `pantocat show`.

use super::args::CaseArgs;
use super::case_args::load;
use pantocat::Result;
use pantocat::case::{self, Case};

/// Lists the built-in cases with their descriptions.
pub fn cases() -> Result<()> {
    for (name, text) in case::BUILTIN {
        let c = Case::from_toml(text)?;
        println!("{name:<18} {}", c.description);
    }
    Ok(())
}

/// Prints a case resolved, with units and provenance.
pub fn show(args: CaseArgs) -> Result<()> {
    let (c, src) = load(&args.case, None, &args.set)?;
    print!("{}", case::describe(&c, &src));
    Ok(())
}
