//! Output safety (issue 16, item 1 and the standard-output part of item 5): `flathand plan` never
//! deletes what it did not write, refuses the directories it must never write, keeps foreign files on
//! a re-plan, resolves `..` and symbolic links, survives concurrent runs and crashes, and `plot` /
//! `animate` keep the previous file when writing fails; a closed or full standard output ends
//! without a panic. Each test is one reproducer of the issue; `docs/reliability.md` lists them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const MARKER: &str = ".flathand-plan.json";
const PLAN_FILES: [&str; 4] = ["trajectory.csv", "torques.csv", "plan.json", "report.json"];

fn flathand() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flathand"))
}

fn planar_disc() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/planar_disc.toml"
    ))
}

/// `flathand plan hands/planar_disc.toml --out OUT [extra…]` run in `cwd`.
fn plan(cwd: &Path, out: impl AsRef<std::ffi::OsStr>, extra: &[&str]) -> Output {
    flathand()
        .current_dir(cwd)
        .arg("plan")
        .arg(planar_disc())
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn assert_success(output: &Output) {
    assert!(output.status.success(), "{}", stderr(output));
}

/// Exit code 2 with one line on stderr containing every one of `words`.
fn assert_refused(output: &Output, words: &[&str]) {
    let text = stderr(output);
    assert_eq!(output.status.code(), Some(2), "{text}");
    assert_eq!(text.lines().count(), 1, "{text}");
    for word in words {
        assert!(text.contains(word), "`{word}` not in: {text}");
    }
}

/// The entries of `dir`, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Every plan file and the marker are in `dir`, and `trajectory.csv` is a whole plan (1001 rows).
fn assert_plan(dir: &Path) {
    for file in PLAN_FILES.iter().chain([&MARKER]) {
        assert!(dir.join(file).is_file(), "{} has no {file}", dir.display());
    }
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert_eq!(text.lines().count(), 1002, "{}", dir.display());
}

/// Runs `flathand ARGS` under `sh` with a file-size limit of `blocks` (512-byte blocks in POSIX
/// `ulimit -f`): with `ignore = true` the signal SIGXFSZ is ignored, so that a write beyond the
/// limit fails with EFBIG as on a full disk; otherwise the process is killed by the signal in the
/// middle of its write, as by a crash (`kill -9`).
fn limited(cwd: &Path, blocks: u32, ignore: bool, args: &[std::ffi::OsString]) -> Output {
    let trap = if ignore { "trap '' XFSZ; " } else { "" };
    Command::new("sh")
        .current_dir(cwd)
        .arg("-c")
        .arg(format!("{trap}ulimit -f {blocks}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_flathand"))
        .args(args)
        .output()
        .unwrap()
}

/// The arguments `plan hands/planar_disc.toml --out OUT`.
fn plan_args(out: &Path) -> Vec<std::ffi::OsString> {
    vec![
        "plan".into(),
        planar_disc().into(),
        "--out".into(),
        out.into(),
    ]
}

/// The bytes of every file in `dir` (not recursive) but flathand's staging files, by name.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    entries(dir)
        .into_iter()
        .filter(|n| dir.join(n).is_file() && !n.contains(".flathand-staging-"))
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap();
            (n, bytes)
        })
        .collect()
}

#[test]
fn a_foreign_directory_is_refused_and_force_keeps_its_files() {
    // `mkdir -p d/sub; echo x > d/thesis.tex; flathand plan … --out d` deleted both
    let root = tempfile::tempdir().unwrap();
    let d = root.path().join("d");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("thesis.tex"), "x\n").unwrap();
    std::fs::write(d.join("sub/chapter.tex"), "y\n").unwrap();
    let refused = plan(root.path(), &d, &[]);
    assert_refused(&refused, &["d", "--force", MARKER]);
    assert_eq!(entries(&d), ["sub", "thesis.tex"]);
    assert_eq!(entries(root.path()), ["d"], "no staging left");
    // the deliberate case: the plan's files are written, the rest stays
    assert_success(&plan(root.path(), &d, &["--force"]));
    assert_plan(&d);
    assert_eq!(
        std::fs::read_to_string(d.join("thesis.tex")).unwrap(),
        "x\n"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("sub/chapter.tex")).unwrap(),
        "y\n"
    );
    assert_eq!(entries(root.path()), ["d"], "no staging left");
}

/// Another tool's plan directory (files named as the output contract names them, no marker) is not
/// flathand's: refused without `--force`, and nothing in it is deleted or overwritten.
#[test]
fn another_tools_plan_directory_is_not_taken_for_flathands() {
    let root = tempfile::tempdir().unwrap();
    let d = root.path().join("other");
    std::fs::create_dir(&d).unwrap();
    for (name, text) in [
        ("trajectory.csv", "t,x\n0,1\n"),
        ("plan.json", "{}"),
        ("torques.csv", "t,tau1_1\n0,2\n"),
    ] {
        std::fs::write(d.join(name), text).unwrap();
    }
    let before = snapshot(&d);
    let refused = plan(root.path(), &d, &[]);
    assert_refused(&refused, &["other", "--force", MARKER]);
    assert_eq!(snapshot(&d), before, "the other tool's files are untouched");
}

#[test]
fn the_hand_files_directory_and_its_parents_are_refused_even_with_force() {
    // `--out` pointing at the folder of the hand file deleted the hand file
    let root = tempfile::tempdir().unwrap();
    let folder = root.path().join("hands");
    std::fs::create_dir(&folder).unwrap();
    let hand = folder.join("disc.toml");
    std::fs::copy(planar_disc(), &hand).unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    for (out, force) in [
        (&folder, false),
        (&folder, true),
        (&root.path().to_path_buf(), true),
    ] {
        let mut command = flathand();
        command
            .current_dir(elsewhere.path())
            .arg("plan")
            .arg(&hand)
            .arg("--out")
            .arg(out);
        if force {
            command.arg("--force");
        }
        let output = command.output().unwrap();
        assert_refused(&output, &["hand file"]);
    }
    assert_eq!(entries(&folder), ["disc.toml"]);
    assert_eq!(
        std::fs::read(&hand).unwrap(),
        std::fs::read(planar_disc()).unwrap()
    );
}

#[test]
fn the_working_directory_its_parents_home_and_root_are_refused() {
    // `--out "$PWD"` emptied the working directory
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("work");
    std::fs::create_dir(&work).unwrap();
    std::fs::write(work.join("notes.txt"), "mine").unwrap();
    for out in [work.as_os_str(), ".".as_ref(), "..".as_ref()] {
        for extra in [&[][..], &["--force"][..]] {
            assert_refused(&plan(&work, out, extra), &["current directory"]);
        }
    }
    let home = root.path().join("home");
    std::fs::create_dir(&home).unwrap();
    let output = flathand()
        .current_dir(&work)
        .env("HOME", &home)
        .arg("plan")
        .arg(planar_disc())
        .arg("--out")
        .arg(&home)
        .arg("--force")
        .output()
        .unwrap();
    assert_refused(&output, &["home directory"]);
    assert_refused(&plan(&work, "/", &["--force"]), &["root directory"]);
    assert_eq!(entries(&work), ["notes.txt"]);
    assert_eq!(entries(&home), Vec::<String>::new());
}

#[test]
fn bare_flathand_refuses_a_foreign_out_directory() {
    // bare `flathand` emptied an existing `./out`
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("results.ods"), "mine").unwrap();
    let output = flathand().current_dir(root.path()).output().unwrap();
    assert_refused(&output, &["out", "--force"]);
    assert_eq!(entries(&out), ["results.ods"]);
    assert_eq!(entries(root.path()), ["out"]);
}

#[test]
fn replanning_keeps_figures_animation_and_notes() {
    // re-planning wiped the figures written into the plan directory
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    assert_success(&plan(root.path(), &out, &[]));
    let plot = flathand().arg("plot").arg(&out).output().unwrap();
    assert_success(&plot);
    let animate = flathand().arg("animate").arg(&out).output().unwrap();
    assert_success(&animate);
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let figures = snapshot(&out.join("figures"));
    assert_eq!(figures.len(), 6);
    let animation = std::fs::read(out.join("animation.svg")).unwrap();
    // a second plan with another duration: the plan files change, the rest stays
    let text = std::fs::read_to_string(planar_disc()).unwrap();
    let other = root.path().join("slower.toml");
    let changed = text.replace("duration = 1.0", "duration = 1.5");
    assert_ne!(changed, text, "the hand file has `duration = 1.0`");
    std::fs::write(&other, changed).unwrap();
    let output = flathand()
        .current_dir(root.path())
        .arg("plan")
        .arg(&other)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&output);
    assert_plan(&out);
    let trajectory = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last_time: f64 = trajectory
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (last_time - 1.5).abs() < 1e-12,
        "the new plan is in place: {last_time}"
    );
    assert_eq!(snapshot(&out.join("figures")), figures);
    assert_eq!(std::fs::read(out.join("animation.svg")).unwrap(), animation);
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let mut expected: Vec<String> = PLAN_FILES.iter().map(|s| s.to_string()).collect();
    expected.extend(
        [MARKER, "animation.svg", "figures", "notes.txt"]
            .iter()
            .map(|s| s.to_string()),
    );
    expected.sort();
    assert_eq!(entries(&out), expected);
    assert_eq!(entries(root.path()), ["plan", "slower.toml"]);
    let marker: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(MARKER)).unwrap()).unwrap();
    assert_eq!(marker["format"], 1);
    assert_eq!(marker["complete"], true);
    assert_eq!(marker["files"], serde_json::json!(PLAN_FILES));
}

#[test]
fn dot_dot_in_out_is_resolved_on_the_real_directories() {
    // `--out sb/x/../x` exited 2 after `sb/x` had been moved away
    let root = tempfile::tempdir().unwrap();
    let sb = root.path().join("sb");
    assert_success(&plan(root.path(), "sb/x", &[]));
    std::fs::write(sb.join("x/notes.txt"), "mine").unwrap();
    assert_success(&plan(root.path(), "sb/x/../x", &[]));
    assert_plan(&sb.join("x"));
    assert_eq!(entries(&sb), ["x"]);
    assert_eq!(
        std::fs::read_to_string(sb.join("x/notes.txt")).unwrap(),
        "mine"
    );
    // missing parents are created; `..` after a missing directory is taken lexically
    assert_success(&plan(root.path(), "new/y/../z", &[]));
    assert_eq!(entries(&root.path().join("new")), ["z"]);
    assert_plan(&root.path().join("new/z"));
    assert_success(&plan(root.path(), "a/b/c", &[]));
    assert_plan(&root.path().join("a/b/c"));
}

#[test]
fn a_symlinked_out_is_followed_and_never_replaced() {
    let root = tempfile::tempdir().unwrap();
    let real = root.path().join("real");
    std::fs::create_dir(&real).unwrap();
    let link = root.path().join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    assert_success(&plan(root.path(), &link, &[]));
    assert_success(&plan(root.path(), &link, &[]));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_plan(&real);
    // a link to nothing is refused and stays a link
    let dangling = root.path().join("dangling");
    std::os::unix::fs::symlink(root.path().join("nowhere"), &dangling).unwrap();
    assert_refused(&plan(root.path(), &dangling, &[]), &["symbolic link"]);
    assert!(std::fs::symlink_metadata(&dangling)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(!root.path().join("nowhere").exists());
    assert_eq!(entries(root.path()), ["dangling", "link", "real"]);
}

#[test]
fn a_read_only_subfolder_is_kept_or_nothing_changes() {
    // with a read-only subfolder in the old directory, exit 2 came after the new plan was in place
    // and the old contents were half deleted
    use std::os::unix::fs::PermissionsExt;
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    assert_success(&plan(root.path(), &out, &[]));
    let locked = out.join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::write(locked.join("data.txt"), "mine").unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    let result = plan(root.path(), &out, &[]);
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    assert_success(&result);
    assert_plan(&out);
    assert_eq!(
        std::fs::read_to_string(locked.join("data.txt")).unwrap(),
        "mine"
    );
    // the same in a directory flathand did not write: refused before anything changed
    let foreign = root.path().join("foreign");
    std::fs::create_dir_all(foreign.join("locked")).unwrap();
    std::fs::write(foreign.join("locked/data.txt"), "mine").unwrap();
    std::fs::set_permissions(
        foreign.join("locked"),
        std::fs::Permissions::from_mode(0o555),
    )
    .unwrap();
    let result = plan(root.path(), &foreign, &[]);
    std::fs::set_permissions(
        foreign.join("locked"),
        std::fs::Permissions::from_mode(0o755),
    )
    .unwrap();
    assert_refused(&result, &["foreign", "--force"]);
    assert_eq!(entries(&foreign), ["locked"]);
    assert_eq!(entries(&foreign.join("locked")), ["data.txt"]);
    assert_eq!(entries(root.path()), ["foreign", "plan"]);
}

#[test]
fn ten_concurrent_plans_to_one_directory_all_succeed_and_leave_nothing_hidden() {
    // ten concurrent plans failed 7 % of the time ("Directory not empty") and left `.previous`
    // folders
    for round in 0..2 {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("plan");
        if round == 1 {
            // the second round starts from an existing plan directory with a user's file
            assert_success(&plan(root.path(), &out, &[]));
            std::fs::write(out.join("notes.txt"), "mine").unwrap();
        }
        let children: Vec<_> = (0..10)
            .map(|_| {
                flathand()
                    .current_dir(root.path())
                    .arg("plan")
                    .arg(planar_disc())
                    .arg("--out")
                    .arg(&out)
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for child in children {
            let output = child.wait_with_output().unwrap();
            assert_success(&output);
        }
        assert_eq!(entries(root.path()), ["plan"], "round {round}");
        assert_plan(&out);
        let hidden: Vec<String> = entries(&out)
            .into_iter()
            .filter(|n| n.starts_with('.') && n != MARKER)
            .collect();
        assert!(hidden.is_empty(), "round {round}: {hidden:?}");
        if round == 1 {
            assert_eq!(
                std::fs::read_to_string(out.join("notes.txt")).unwrap(),
                "mine"
            );
        }
    }
}

#[test]
fn a_plan_killed_mid_write_leaves_staging_that_the_next_run_removes() {
    // a `kill -9` mid-write left a 434 MB `.partial` folder forever
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    let args = plan_args(&out);
    // trajectory.csv has about 870 kB: 64 blocks of 512 bytes kill the process in its write
    let killed = limited(root.path(), 64, false, &args);
    assert_eq!(killed.status.code(), None, "killed by a signal");
    let left = entries(root.path());
    assert_eq!(left.len(), 1, "{left:?}");
    assert!(left[0].starts_with(".plan.flathand-staging-"), "{left:?}");
    assert!(!out.exists());
    assert_success(&plan(root.path(), &out, &[]));
    assert_eq!(entries(root.path()), ["plan"]);
    assert_plan(&out);

    // killed while re-planning an existing directory: the old plan is intact, the staging inside it
    // is removed by the next run
    let before = snapshot(&out);
    let killed = limited(root.path(), 64, false, &args);
    assert_eq!(killed.status.code(), None, "killed by a signal");
    assert_eq!(snapshot(&out), before);
    let hidden = entries(&out)
        .into_iter()
        .filter(|n| n.starts_with(".plan.flathand-staging-"))
        .count();
    assert_eq!(hidden, 1);
    assert_success(&plan(root.path(), &out, &[]));
    let hidden: Vec<String> = entries(&out)
        .into_iter()
        .filter(|n| n.starts_with('.') && n != MARKER)
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
    assert_eq!(entries(root.path()), ["plan"]);
}

#[test]
fn only_stale_staging_of_flathand_is_removed() {
    let root = tempfile::tempdir().unwrap();
    // a dead owner (no such process id), a live owner (this test), a user's look-alikes
    let dead = root
        .path()
        .join(".plan.flathand-staging-4000000000-0-0123456789abcdef");
    let live = root.path().join(format!(
        ".plan.flathand-staging-{}-0-0123456789abcdef",
        std::process::id()
    ));
    let user = root.path().join(".plan.previous-123");
    let other = root
        .path()
        .join(".other.flathand-staging-4000000000-0-0123456789abcdef");
    for dir in [&dead, &live, &user, &other] {
        std::fs::create_dir(dir).unwrap();
        std::fs::write(dir.join("trajectory.csv"), "partial").unwrap();
    }
    // a stale staging folder that holds a file flathand never writes is emptied of flathand's files
    // only and kept
    let odd = root
        .path()
        .join(".plan.flathand-staging-4000000001-0-0123456789abcdef");
    std::fs::create_dir(&odd).unwrap();
    std::fs::write(odd.join("thesis.tex"), "mine").unwrap();
    std::fs::write(odd.join("plan.json"), "partial").unwrap();
    assert_success(&plan(root.path(), "plan", &[]));
    assert!(!dead.exists());
    assert!(live.join("trajectory.csv").exists());
    assert!(user.join("trajectory.csv").exists());
    assert!(other.join("trajectory.csv").exists());
    assert_eq!(entries(&odd), ["thesis.tex"]);
}

#[test]
fn a_full_disk_during_a_plan_changes_nothing() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    assert_success(&plan(root.path(), &out, &[]));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = snapshot(&out);
    let args = plan_args(&out);
    let full = limited(root.path(), 64, true, &args);
    assert_eq!(full.status.code(), Some(2), "{}", stderr(&full));
    assert!(
        stderr(&full).contains("trajectory.csv"),
        "{}",
        stderr(&full)
    );
    assert_eq!(snapshot(&out), before);
    assert_eq!(entries(root.path()), ["plan"]);
    let fresh = root.path().join("fresh");
    let args = plan_args(&fresh);
    let full = limited(root.path(), 64, true, &args);
    assert_eq!(full.status.code(), Some(2), "{}", stderr(&full));
    assert_eq!(entries(root.path()), ["plan"], "nothing written");
}

#[test]
fn plot_and_animate_keep_the_previous_files_when_writing_fails() {
    // on a full disk `plot` and `animate` left truncated files (and `animate` destroyed the
    // previous SVG)
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    assert_success(&plan(root.path(), &out, &[]));
    assert_success(&flathand().arg("plot").arg(&out).output().unwrap());
    assert_success(&flathand().arg("animate").arg(&out).output().unwrap());
    let figures = snapshot(&out.join("figures"));
    let animation = std::fs::read(out.join("animation.svg")).unwrap();
    assert!(figures.iter().all(|(_, bytes)| bytes.len() > 8 * 512));
    assert!(animation.len() > 8 * 512);
    for kill in [false, true] {
        for command in ["plot", "animate"] {
            let args = [command.into(), out.clone().into_os_string()];
            let failed = limited(root.path(), 8, !kill, &args);
            assert!(!failed.status.success(), "{command}");
            if !kill {
                assert_eq!(failed.status.code(), Some(2), "{}", stderr(&failed));
                assert_eq!(stderr(&failed).lines().count(), 1, "{}", stderr(&failed));
            }
            assert_eq!(snapshot(&out.join("figures")), figures, "{command}");
            assert_eq!(
                std::fs::read(out.join("animation.svg")).unwrap(),
                animation,
                "{command}"
            );
        }
    }
    // a killed run leaves staging files; the next run removes them and writes the same files
    assert_success(&flathand().arg("plot").arg(&out).output().unwrap());
    assert_success(&flathand().arg("animate").arg(&out).output().unwrap());
    assert_eq!(snapshot(&out.join("figures")), figures);
    assert_eq!(entries(&out.join("figures")).len(), 6, "no staging left");
    assert!(entries(&out)
        .iter()
        .all(|n| !n.contains("flathand-staging")));
    // missing parents of the animation file are created; a symbolic link to it is followed
    let nested = root.path().join("movies/a/anim.svg");
    let output = flathand()
        .arg("animate")
        .arg(&out)
        .arg("--out")
        .arg(&nested)
        .output()
        .unwrap();
    assert_success(&output);
    assert_eq!(std::fs::read(&nested).unwrap(), animation);
    let link = root.path().join("anim-link.svg");
    std::os::unix::fs::symlink(&nested, &link).unwrap();
    std::fs::write(&nested, "old").unwrap();
    let output = flathand()
        .arg("animate")
        .arg(&out)
        .arg("--out")
        .arg(&link)
        .output()
        .unwrap();
    assert_success(&output);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read(&nested).unwrap(), animation);
}

#[test]
fn a_closed_standard_output_ends_quietly_and_the_plan_is_written() {
    // `flathand plan … | head -n 1` panicked (exit 101) after the plan was written
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    let run = |args: &[&std::ffi::OsStr]| {
        // a pipe whose reading end is closed before the command starts
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        flathand()
            .current_dir(root.path())
            .args(args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap()
    };
    let hand = planar_disc();
    let plan_args = [
        "plan".as_ref(),
        hand.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    for args in [
        &plan_args[..],
        &["plot".as_ref(), out.as_os_str()][..],
        &["animate".as_ref(), out.as_os_str()][..],
        &["analyze".as_ref(), "unicycle".as_ref()][..],
    ] {
        let output = run(args);
        assert_eq!(
            output.status.code(),
            Some(141),
            "{args:?}: {}",
            stderr(&output)
        );
        assert!(output.stderr.is_empty(), "{args:?}: {}", stderr(&output));
    }
    assert_plan(&out);
    assert_eq!(entries(&out.join("figures")).len(), 6);
    assert!(out.join("animation.svg").is_file());
}

#[test]
fn a_full_standard_output_is_one_error_line_and_the_plan_is_written() {
    // `flathand plan … > /dev/full` panicked (exit 101) after the plan was written
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let output = flathand()
        .current_dir(root.path())
        .arg("plan")
        .arg(planar_disc())
        .arg("--out")
        .arg(&out)
        .stdout(full)
        .output()
        .unwrap();
    let text = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{text}");
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(
        text.contains("standard output") && !text.contains("panicked"),
        "{text}"
    );
    assert_plan(&out);
}
