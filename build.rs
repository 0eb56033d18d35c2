//! Records the git revision the binary was built from (HDF5 maps carry it).
//!
//! Cargo reruns this script only when a file it names changes. A commit rewrites the
//! file of the branch HEAD points to (`refs/heads/<branch>`, or `packed-refs`), not
//! `HEAD` itself and not the `refs` directory's own time stamp, so those are the files
//! named here; in a worktree they live in the repository's common git directory.
use std::path::PathBuf;
use std::process::Command;

/// `git <args>`'s first line of output, if git runs and succeeds.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let revision = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=HEXAMAP_GIT_REVISION={revision}");
    let (Some(git_dir), Some(common_dir)) = (
        git(&["rev-parse", "--git-dir"]),
        git(&["rev-parse", "--git-common-dir"]),
    ) else {
        // Not a git checkout (a source archive): nothing to watch.
        return;
    };
    let (git_dir, common_dir) = (PathBuf::from(git_dir), PathBuf::from(common_dir));
    let mut watched = vec![git_dir.join("HEAD"), common_dir.join("packed-refs")];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(common_dir.join(branch));
    }
    // Only files that exist: cargo reruns the script on every build for a missing one.
    for path in watched.iter().filter(|p| p.exists()) {
        println!("cargo:rerun-if-changed={}", path.display());
    }
}
