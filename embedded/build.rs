//! Puts `memory.x` on the linker's search path for cortex-m-rt's `link.x`, and links with it;
//! links libgcc's double-precision arithmetic ahead of compiler-builtins'.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::{env, fs};

/// GNU's libgcc for the Cortex-M4F (hard-float ABI), from `gcc-arm-none-eabi`.
const LIBGCC_FLAGS: [&str; 5] = [
    "-mthumb",
    "-mcpu=cortex-m4",
    "-mfloat-abi=hard",
    "-mfpu=fpv4-sp-d16",
    "-print-libgcc-file-name",
];

/// Writes `libsoftdouble.a` to `out`: libgcc's hand-written Thumb-2 addition, subtraction,
/// multiplication, comparisons and conversions of doubles (fewer instructions than
/// compiler-builtins' generic Rust), without its division (compiler-builtins' Newton-Raphson
/// one is shorter than libgcc's digit loop), which is renamed out of the way. IEEE 754 fixes
/// the result of each of these operations whichever library implements it, so the bits of
/// everything computed stay those of the host.
fn soft_double(out: &Path) -> Result<(), String> {
    let run = |program: &str, args: &[&str]| -> Result<String, String> {
        let output = Command::new(program)
            .args(args)
            .output()
            .map_err(|e| format!("{program} (from gcc-arm-none-eabi) did not run: {e}"))?;
        if !output.status.success() {
            return Err(format!(
                "{program} {}: {}",
                args.join(" "),
                String::from_utf8_lossy(&output.stderr)
            ));
        }
        Ok(String::from_utf8_lossy(&output.stdout).trim().to_string())
    };
    let libgcc = run("arm-none-eabi-gcc", &LIBGCC_FLAGS)?;
    let archive = out.join("libsoftdouble.a");
    fs::copy(&libgcc, &archive).map_err(|e| format!("cannot copy {libgcc}: {e}"))?;
    let archive_path = archive.to_string_lossy();
    run(
        "arm-none-eabi-objcopy",
        &[
            "--redefine-sym",
            "__aeabi_ddiv=__libgcc_aeabi_ddiv",
            "--redefine-sym",
            "__divdf3=__libgcc_divdf3",
            &archive_path,
        ],
    )?;
    println!("cargo:rerun-if-changed={libgcc}");
    Ok(())
}

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    if fs::write(out.join("memory.x"), include_bytes!("memory.x")).is_err() {
        println!("cargo:warning=could not write memory.x to OUT_DIR");
    }
    println!("cargo:rustc-link-search={}", out.display());
    // In the build script rather than in rustflags: `make embedded` sets RUSTFLAGS for the M7's
    // target-cpu, which would replace a config's rustflags.
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    // A double-precision FPU (the M7's `-C target-cpu=cortex-m7`: rustc's `vfp2`, or `fp64`)
    // computes in hardware what libgcc would emulate.
    let features = env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    let double_fpu = features.split(',').any(|f| f == "vfp2" || f == "fp64");
    if !double_fpu {
        if let Err(e) = soft_double(&out) {
            println!(
                "cargo:warning=pathfollow-firmware needs libgcc's soft double arithmetic: {e}"
            );
            std::process::exit(1);
        }
        println!("cargo:rustc-link-lib=static=softdouble");
    }
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
