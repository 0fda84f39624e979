//! Soak run: every Table 1 bench for 100,000 steps on the CPU solver and 20,000 on the GPU
//! (lavapipe here), reporting whether every particle stayed finite, whether the particle count
//! held, and how long it took.
//!
//! `cargo run --release --example soak` (`-- --cpu-steps N --gpu-steps N` to change the
//! counts, `-- --cpu` or `-- --gpu` for one backend). The test suite runs a short version.

#[path = "../tests/support/headless.rs"]
mod headless;
#[path = "../tests/support/soak.rs"]
mod soak;

use bevy_sph_fire::paper::TestBench;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let count = |flag: &str, default: u64| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |v| v.parse().expect("a step count"))
    };
    let (cpu_steps, gpu_steps) = (count("--cpu-steps", 100_000), count("--gpu-steps", 20_000));
    let only_gpu = args.iter().any(|a| a == "--gpu");
    let only_cpu = args.iter().any(|a| a == "--cpu");
    let mut failed = false;
    for bench in TestBench::ALL {
        if !only_gpu {
            let report = soak::soak_cpu(bench, cpu_steps);
            println!("{report}");
            failed |= !report.held();
        }
        if !only_cpu {
            match headless::headless_gpu_app(bench.settings(), bench.settings().time_step) {
                Ok(app) => {
                    let report = soak::soak_gpu(app, bench, gpu_steps, |app, volume, steps| {
                        headless::read_particles(app, volume, steps)
                    });
                    println!("{report}");
                    failed |= !report.held();
                }
                Err(reason) => {
                    println!("{bench:?} on the GPU: no usable adapter ({reason})");
                    failed = true;
                }
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
}
