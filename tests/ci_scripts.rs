//! Issue 16: on a machine without the nightly toolchain the fuzz step of `.ci/run`
//! (scripts/test runs scripts/fuzz) and the sanitizer script say so and succeed, instead
//! of failing the run. A `rustup` first on PATH that lists only stable stands in for
//! such a machine.

use std::os::unix::fs::PermissionsExt;
use std::process::Command;

#[test]
fn fuzz_and_sanitize_say_so_and_skip_without_nightly() {
    let root = mrd_aas::workspace_root();
    let bin = std::env::temp_dir().join(format!("mrd-aas-no-nightly-{}", std::process::id()));
    std::fs::create_dir_all(&bin).unwrap();
    let rustup = bin.join("rustup");
    std::fs::write(
        &rustup,
        "#!/bin/sh\necho 'stable-x86_64-unknown-linux-gnu (default)'\n",
    )
    .unwrap();
    std::fs::set_permissions(&rustup, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    for (script, args, said) in [
        (
            "scripts/fuzz",
            &[][..],
            "scripts/fuzz: no nightly toolchain (rustup toolchain install nightly): fuzzing skipped",
        ),
        (
            "scripts/sanitize",
            &["--asan-only"][..],
            "scripts/sanitize: no nightly toolchain: AddressSanitizer skipped",
        ),
    ] {
        let out = Command::new(root.join(script))
            .args(args)
            .env("PATH", &path)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{script}: {:?}\n{text}{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains(said), "{script} said: {text}");
    }
    let _ = std::fs::remove_dir_all(&bin);
}
