//! placeholder
use anyhow::Result;
pub fn run(_o: &std::path::Path) -> Result<()> {
    Ok(())
}
