//! `geokeep config show`: the resolved configuration as TOML.

use super::shared::ConfigSource;
use anyhow::Result;
use clap::Subcommand;

#[derive(Subcommand, Debug)]
pub enum ConfigAction {
    /// Print the resolved configuration as TOML.
    Show(ConfigSource),
}

pub fn run(action: ConfigAction) -> Result<()> {
    match action {
        ConfigAction::Show(src) => {
            print!("{}", src.load()?.to_toml());
            Ok(())
        }
    }
}
