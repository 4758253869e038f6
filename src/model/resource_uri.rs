//! Where the file of a ROS resource URI is: a URDF's `<mesh filename>`, a robot
//! config's `urdf`. And, the other way round, the `package://` URI of a file inside a
//! package (what `setup` writes, so that a config moves with its package).
//!
//! * `package://PKG/path`: `path` inside the ROS package `PKG`, found along
//!   `ROS_PACKAGE_PATH` (colon-separated folders, searched in order) as rospack finds
//!   packages: each folder is walked down until a folder holding a `package.xml`, which
//!   is a package (its own sub-folders are not searched further); hidden folders and
//!   folders holding a `CATKIN_IGNORE` or `rospack_nosubdirs` file are skipped. The
//!   package is the first whose `package.xml` `<name>` is `PKG` (rospack's rule); if none
//!   is, the first package folder *named* `PKG` (the rule of `roslib`-free loaders such as
//!   Pinocchio's, which example-robot-data relies on: its `package.xml` is named
//!   `example_robot_descriptions`, its URDFs say `package://example-robot-data/`).
//! * `file:///abs/path`: that path (no percent-decoding).
//! * any other text without a scheme: a path, relative ones taken from the URDF file's
//!   folder — or, for URDF text without a file (`/robot_description`), from the current
//!   directory.
//!
//! Other schemes (`http://`, `model://`) are refused.

use std::path::{Path, PathBuf};

/// How deep below each `ROS_PACKAGE_PATH` entry packages are looked for (rospack has no
/// limit; a bound keeps a path entry such as `/` from walking the whole disk).
const MAX_SEARCH_DEPTH: usize = 8;

/// The file a URI names. `urdf_dir` is the URDF file's folder (`None`: the current
/// directory); `ros_package_path` the value of `ROS_PACKAGE_PATH` (`None`: unset).
///
/// The error is a sentence saying what was tried: the resolved path, or the folders
/// searched for the package.
pub fn resolve_uri(
    uri: &str,
    urdf_dir: Option<&Path>,
    ros_package_path: Option<&str>,
) -> Result<PathBuf, String> {
    if let Some(rest) = uri.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').unwrap_or((rest, ""));
        if package.is_empty() || inner.is_empty() {
            return Err(format!("'{uri}' is not package://PACKAGE/path/inside/it"));
        }
        let roots: Vec<&str> = ros_package_path
            .unwrap_or("")
            .split(':')
            .filter(|p| !p.is_empty())
            .collect();
        if roots.is_empty() {
            return Err(format!(
                "package '{package}' cannot be found: ROS_PACKAGE_PATH is not set"
            ));
        }
        return match find_package(package, &roots) {
            Some(dir) => Ok(dir.join(inner)),
            None => Err(format!(
                "package '{package}' not found along ROS_PACKAGE_PATH={} (no package.xml named \
                 '{package}' and no package folder of that name)",
                roots.join(":")
            )),
        };
    }
    let path = match uri.strip_prefix("file://") {
        Some(path) => path,
        None if uri.contains("://") => {
            return Err(format!(
                "'{uri}': unsupported URI scheme (use package://, file:// or a path)"
            ));
        }
        None => uri,
    };
    if path.is_empty() {
        return Err("the file name is empty".into());
    }
    let path = Path::new(path);
    Ok(match urdf_dir {
        Some(dir) if path.is_relative() => dir.join(path),
        _ => path.to_path_buf(),
    })
}

/// The `package://PKG/path` URI of `file` when it lies inside a package found along
/// `ros_package_path` (PKG: the package's `package.xml` `<name>`, which rospack's
/// `$(find PKG)` and [`resolve_uri`] both find), else `None`.
pub fn package_uri_of(file: &Path, ros_package_path: Option<&str>) -> Option<String> {
    let file = std::path::absolute(file).ok()?;
    let roots: Vec<PathBuf> = ros_package_path
        .unwrap_or("")
        .split(':')
        .filter(|p| !p.is_empty())
        .filter_map(|p| std::path::absolute(p).ok())
        .collect();
    let mut dir = file.parent();
    while let Some(d) = dir {
        if !roots.iter().any(|r| d.starts_with(r)) {
            return None;
        }
        let manifest = d.join("package.xml");
        if manifest.is_file() {
            let name = manifest_name(&manifest)?;
            let inner = file.strip_prefix(d).ok()?;
            let uri = format!("package://{name}/{}", inner.display());
            // Only a URI that resolves back to the file (no other package of that name
            // earlier on the path).
            return (resolve_uri(&uri, None, ros_package_path).ok()? == file).then_some(uri);
        }
        dir = d.parent();
    }
    None
}

/// The folder of package `name` along `roots` (see the module docs for the rule).
fn find_package(name: &str, roots: &[&str]) -> Option<PathBuf> {
    let mut packages = Vec::new();
    for root in roots {
        collect_packages(Path::new(root), 0, &mut packages);
    }
    let by_manifest = packages.iter().find(|(_, n)| n.as_deref() == Some(name));
    let by_folder = || {
        packages
            .iter()
            .find(|(dir, _)| dir.file_name().is_some_and(|f| f == name))
    };
    by_manifest.or_else(by_folder).map(|(dir, _)| dir.clone())
}

/// Every package folder at or below `dir`, with its `package.xml` `<name>` (`None` when
/// the manifest cannot be read), in walk order.
fn collect_packages(dir: &Path, depth: usize, out: &mut Vec<(PathBuf, Option<String>)>) {
    let manifest = dir.join("package.xml");
    if manifest.is_file() {
        out.push((dir.to_path_buf(), manifest_name(&manifest)));
        return;
    }
    if depth >= MAX_SEARCH_DEPTH
        || dir.join("CATKIN_IGNORE").exists()
        || dir.join("rospack_nosubdirs").exists()
    {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut subdirs: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    // Directory order is the file system's: sort for a deterministic choice.
    subdirs.sort();
    for sub in subdirs {
        collect_packages(&sub, depth + 1, out);
    }
}

/// The `<name>` of a `package.xml`.
fn manifest_name(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let doc = roxmltree::Document::parse(&text).ok()?;
    doc.root_element()
        .children()
        .find(|n| n.has_tag_name("name"))
        .and_then(|n| n.text())
        .map(|t| t.trim().to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn package(dir: &Path, folder: &str, name: &str) -> PathBuf {
        let p = dir.join(folder);
        std::fs::create_dir_all(&p).unwrap();
        std::fs::write(
            p.join("package.xml"),
            format!("<package format=\"2\"><name>{name}</name></package>"),
        )
        .unwrap();
        p
    }

    #[test]
    fn packages_are_found_by_manifest_name_then_by_folder_name() {
        let tmp = tempfile::tempdir().unwrap();
        let share = tmp.path().join("share");
        let by_name = package(&share, "a/some_folder", "robot_description");
        let by_folder = package(&share, "example-robot-data", "example_robot_descriptions");
        // Inside a package nothing is searched further.
        package(&by_folder, "nested", "nested_pkg");
        let path = share.to_str().unwrap();
        let resolve = |uri: &str| resolve_uri(uri, None, Some(path));
        assert_eq!(
            resolve("package://robot_description/meshes/a.stl").unwrap(),
            by_name.join("meshes/a.stl")
        );
        assert_eq!(
            resolve("package://example-robot-data/robots/x.dae").unwrap(),
            by_folder.join("robots/x.dae")
        );
        // The manifest name wins over a folder of that name.
        package(&share, "b/robot_description", "other_name");
        assert_eq!(
            resolve("package://robot_description/m.stl").unwrap(),
            by_name.join("m.stl")
        );
        let missing = resolve("package://nested_pkg/m.stl").unwrap_err();
        assert!(
            missing.contains("nested_pkg") && missing.contains(path),
            "{missing}"
        );
        let unset = resolve_uri("package://robot_description/m.stl", None, None);
        assert!(unset.unwrap_err().contains("ROS_PACKAGE_PATH is not set"));
        assert!(resolve("package://robot_description").is_err());
    }

    #[test]
    fn files_and_relative_paths_resolve_against_the_urdf_folder() {
        let dir = Path::new("/robots/urdf");
        assert_eq!(
            resolve_uri("file:///data/m.stl", Some(dir), None).unwrap(),
            PathBuf::from("/data/m.stl")
        );
        assert_eq!(
            resolve_uri("meshes/m.stl", Some(dir), None).unwrap(),
            PathBuf::from("/robots/urdf/meshes/m.stl")
        );
        assert_eq!(
            resolve_uri("meshes/m.stl", None, None).unwrap(),
            PathBuf::from("meshes/m.stl")
        );
        assert!(
            resolve_uri("http://example.org/m.stl", Some(dir), None)
                .unwrap_err()
                .contains("unsupported URI scheme")
        );
    }
}
