//! Where layouts come from: the project's own layouts (embedded in the binary), a directory, or a path.
//!
//! The kitchen crate parses layout text and does no I/O; this crate is the one place that reads layout files
//! from disk. The embedded set is every `*.layout` file in the repository's top-level `layouts/` directory
//! at build time (see `build.rs`), so `coach` works from any directory without the repository beside it.
//!
//! Lookup order for a name (see [`find`]): each extra directory, then `./layouts`, then the embedded set,
//! so a file on disk can shadow a built-in layout while it is being edited.

#![warn(missing_docs)]

use std::path::{Path, PathBuf};

use kitchen::layout::LayoutError;
use kitchen::Layout;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// The text of the embedded layout `name`, if there is one.
pub fn builtin(name: &str) -> Option<&'static str> {
    embedded::EMBEDDED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The names of all embedded layouts, sorted.
pub fn builtin_names() -> Vec<&'static str> {
    embedded::EMBEDDED.iter().map(|(n, _)| *n).collect()
}

/// Parses the embedded layout `name` (origin `builtin:NAME`); `None` if there is no such layout.
pub fn parse_builtin(name: &str) -> Option<Result<Layout, LayoutError>> {
    builtin(name).map(|text| Layout::parse(&format!("builtin:{name}"), name, text))
}

/// Why a layout could not be found or loaded.
#[derive(Debug, thiserror::Error)]
pub enum FindError {
    /// A file was found (or named as a path) but could not be read.
    #[error("cannot read layout file {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file was read but is not a valid layout (the error names file, line and column).
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// No file and no embedded layout has this name.
    #[error("no layout named '{name}': looked for {} and in the built-in set ({})", searched.join(", "), builtin_names().join(", "))]
    NotFound {
        /// The name asked for.
        name: String,
        /// The files that were tried, in order.
        searched: Vec<String>,
    },
}

/// Whether `arg` should be read as a file path rather than looked up as a name.
fn looks_like_path(arg: &str) -> bool {
    arg.ends_with(".layout")
        || arg.contains('/')
        || arg.contains(std::path::MAIN_SEPARATOR)
        || Path::new(arg).is_file()
}

/// Reads and parses one layout file; its origin in errors is the path as given.
pub fn load_file(path: &Path) -> Result<Layout, FindError> {
    let text = std::fs::read_to_string(path).map_err(|source| FindError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("layout");
    Ok(Layout::parse(&path.display().to_string(), name, &text)?)
}

/// Finds a layout by path or by name.
///
/// A path (an existing file, or anything ending in `.layout` or containing a path separator) is read
/// directly. A name is looked up as `NAME.layout` in each of `extra_dirs`, then in `./layouts`, then in the
/// embedded set; the first hit wins. Errors say where it looked.
pub fn find(name_or_path: &str, extra_dirs: &[PathBuf]) -> Result<Layout, FindError> {
    if looks_like_path(name_or_path) {
        return load_file(Path::new(name_or_path));
    }
    let file_name = format!("{name_or_path}.layout");
    let mut searched = Vec::new();
    for dir in extra_dirs
        .iter()
        .map(PathBuf::as_path)
        .chain([Path::new("layouts")])
    {
        let candidate = dir.join(&file_name);
        if candidate.is_file() {
            return load_file(&candidate);
        }
        searched.push(candidate.display().to_string());
    }
    match parse_builtin(name_or_path) {
        Some(parsed) => Ok(parsed?),
        None => Err(FindError::NotFound {
            name: name_or_path.to_string(),
            searched,
        }),
    }
}

/// Most cells (width × height) of a layout that the study server plays or a study file names. The
/// motion planner's tables grow with the square of the open cells (an 80×80 open grid cost 3.3 s
/// and 1.1 GB per game spawn), so a bigger layout is refused up front. 32×32 fits; every
/// built-in layout is under 100 cells.
pub const MAX_SERVED_CELLS: usize = 1024;

/// `Err` with the reason if `layout` has more than [`MAX_SERVED_CELLS`] cells.
pub fn check_served_size(layout: &Layout) -> Result<(), String> {
    let cells = layout.width * layout.height;
    if cells > MAX_SERVED_CELLS {
        return Err(format!(
            "layout {:?} is {}x{} = {cells} cells; the server plays layouts of at most {MAX_SERVED_CELLS} cells",
            layout.name, layout.width, layout.height
        ));
    }
    Ok(())
}
