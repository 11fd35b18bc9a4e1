//! A small file dialog drawn with egui: folders to walk, run folders, checkpoints and clips
//! to open. (No native dialog: it needs no desktop portal or GTK, and works under Xvfb.)

use std::path::{Path, PathBuf};

/// One listed entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// Full path.
    pub path: PathBuf,
    /// A folder (walk into it) rather than a file.
    pub is_dir: bool,
    /// A run folder (has config.toml): opening it shows its latest checkpoint.
    pub is_run: bool,
}

/// The dialog's state.
#[derive(Clone, Debug, Default)]
pub struct FileBrowser {
    /// Shown or not.
    pub open: bool,
    dir: PathBuf,
    entries: Vec<Entry>,
    problem: Option<String>,
}

/// Files worth offering: checkpoints, clips (DeepMimic JSON as .txt or .json).
fn wanted(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e, "safetensors" | "txt" | "json"))
}

/// The entries of `dir`: folders first, then wanted files, each sorted by name.
pub fn list(dir: &Path) -> std::io::Result<Vec<Entry>> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let path = e?.path();
        let is_dir = path.is_dir();
        if is_dir || wanted(&path) {
            let is_run = is_dir && runspec::RunFolder::is_run_folder(&path);
            out.push(Entry {
                path,
                is_dir,
                is_run,
            });
        }
    }
    out.sort_by(|a, b| (!a.is_dir, &a.path).cmp(&(!b.is_dir, &b.path)));
    Ok(out)
}

impl FileBrowser {
    /// Opens the dialog at `dir`.
    pub fn show_at(&mut self, dir: &Path) {
        self.open = true;
        self.go(dir.to_owned());
    }

    fn go(&mut self, dir: PathBuf) {
        match list(&dir) {
            Ok(entries) => {
                self.entries = entries;
                self.problem = None;
            }
            Err(e) => {
                self.entries.clear();
                self.problem = Some(format!("{}: {e}", dir.display()));
            }
        }
        self.dir = dir;
    }

    /// Draws the dialog; returns the path chosen this frame.
    pub fn ui(&mut self, ctx: &egui::Context) -> Option<PathBuf> {
        let mut chosen = None;
        let mut go_to = None;
        let mut open = self.open;
        egui::Window::new("Open")
            .open(&mut open)
            .default_size([420.0, 360.0])
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Up").clicked()
                        && let Some(p) = self.dir.parent()
                    {
                        go_to = Some(p.to_owned());
                    }
                    ui.label(self.dir.display().to_string());
                });
                if let Some(p) = &self.problem {
                    ui.colored_label(egui::Color32::RED, p);
                }
                ui.label("A run folder opens its latest checkpoint; a .safetensors file that checkpoint; a .txt/.json clip plays on the default humanoid.");
                egui::ScrollArea::vertical().show(ui, |ui| {
                    for e in &self.entries {
                        let name = e
                            .path
                            .file_name()
                            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                        let text = if e.is_run {
                            format!("{name}/  (run)")
                        } else if e.is_dir {
                            format!("{name}/")
                        } else {
                            name
                        };
                        ui.horizontal(|ui| {
                            if ui.selectable_label(false, text).clicked() {
                                if e.is_dir && !e.is_run {
                                    go_to = Some(e.path.clone());
                                } else {
                                    chosen = Some(e.path.clone());
                                }
                            }
                            if e.is_run && ui.small_button("browse").clicked() {
                                go_to = Some(e.path.clone());
                            }
                        });
                    }
                });
            });
        if let Some(d) = go_to {
            self.go(d);
        }
        self.open = open && chosen.is_none();
        chosen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_folders_first_and_only_openable_files() {
        let d = std::env::temp_dir().join(format!("viewer-browser-{}", std::process::id()));
        let run = d.join("runs/walk");
        std::fs::create_dir_all(run.join("checkpoints")).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(run.join("config.toml"), "").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(d.join("walk.txt"), "").unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(d.join("notes.md"), "").unwrap_or_else(|e| panic!("{e}"));
        let e = list(&d).unwrap_or_else(|e| panic!("{e}"));
        let names: Vec<_> = e
            .iter()
            .map(|x| {
                x.path
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        assert_eq!(names, ["runs", "walk.txt"]);
        let r = list(&d.join("runs")).unwrap_or_else(|e| panic!("{e}"));
        assert!(r[0].is_run && r[0].is_dir);
    }
}
