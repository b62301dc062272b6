//! A real client: Neovim, headless, with the shipped configuration
//! (editors/nvim/hpd.lua), runs tests/fixtures/lsp/client.lua, which
//! opens the
//! expert crafting library, waits for diagnostics, asks for a hover and a
//! definition, renames a skill, and writes what it got as JSON.

use super::*;

#[test]
fn neovim_gets_diagnostics_hover_definition_and_rename() {
    let nvim = std::env::var("NVIM").unwrap_or_else(|_| "nvim".to_string());
    let runs = |nvim: &str| {
        Command::new(nvim)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !runs(&nvim) && std::env::var_os("NVIM").is_none() {
        // The project installs what its tests need (Debian's package).
        let _ = Command::new("bash").arg(".ci/nvim-env").status();
    }
    let version = Command::new(&nvim).arg("--version").output();
    assert!(
        version.as_ref().is_ok_and(|o| o.status.success()),
        "Neovim (`{nvim}`) is needed for this test and could not be run: install it (`bash .ci/nvim-env`: Debian's `neovim`)"
    );
    let dir = project("nvim", &[]);
    for f in ["crafting.hpd", "crafting-expert.hpd"] {
        std::fs::copy(Path::new("examples").join(f), dir.join(f)).unwrap();
    }
    let out = dir.join("result.json");
    let script = std::fs::canonicalize("tests/fixtures/lsp/client.lua").unwrap();
    let status = Command::new(&nvim)
        .args(["--headless", "--clean", "-n", "-u", "NONE", "-c"])
        .arg(format!("luafile {}", script.display()))
        .env("HPDC", env!("CARGO_BIN_EXE_hpdc"))
        .env("HPD_FILE", dir.join("crafting-expert.hpd"))
        .env("HPD_OUT", &out)
        .env(
            "HPD_CONFIG",
            std::fs::canonicalize("editors/nvim/hpd.lua").unwrap(),
        )
        .stdin(Stdio::null())
        .output()
        .expect("run nvim");
    let text = std::fs::read_to_string(&out).unwrap_or_else(|e| {
        panic!(
            "Neovim wrote no result ({e}); status {:?}\nstdout: {}\nstderr: {}",
            status.status,
            String::from_utf8_lossy(&status.stdout),
            String::from_utf8_lossy(&status.stderr)
        )
    });
    let r: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(r["error"], Value::Null, "{r}");
    // Diagnostics arrived (the expert library has none that are errors).
    assert!(r["diagnostics_received"].as_bool().unwrap(), "{r}");
    assert_eq!(r["errors"], 0, "{r}");
    let hover = r["hover"].as_str().unwrap();
    assert!(
        hover.contains("(composite)") && hover.contains("derived pre"),
        "{hover}"
    );
    let def = r["definition_uri"].as_str().unwrap();
    assert!(def.ends_with("/crafting.hpd"), "{def}");
    assert_eq!(
        r["definition_line"],
        pos16(
            &std::fs::read_to_string(dir.join("crafting.hpd")).unwrap(),
            "skill get_wood",
            0
        )
        .0
    );
    // The rename was applied to the buffer: the old name is gone.
    let renamed = r["renamed_text"].as_str().unwrap();
    assert!(
        renamed.contains("skill stick_kit") && !renamed.contains("make_stick_kit"),
        "{renamed}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
