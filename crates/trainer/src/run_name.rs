//! A run's name, `[train] name`: the run folder's name under `runs_dir`.

use anyhow::Result;

/// Checks that `name` (`[train] name`) is a plain folder name, so that the run folder
/// `<runs_dir>/<name>` lies inside `runs_dir`: not empty, no path separator, not `.` or `..`,
/// no control character.
pub fn check(name: &str) -> Result<()> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.contains(['/', '\\'])
        && !name.chars().any(char::is_control);
    anyhow::ensure!(
        plain,
        "`train.name` = {name:?}: expected a plain folder name (not empty, not '.' or '..', no \
         '/', '\\' or control character, so no absolute path): the run folder is \
         <runs_dir>/<name>, and a path there would write outside runs_dir"
    );
    Ok(())
}
