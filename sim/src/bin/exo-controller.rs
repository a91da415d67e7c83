//! `exo-controller`: the host controller process started by `exo sim` (see
//! `exo_sim::controller_process`).

fn main() -> std::process::ExitCode {
    exo_sim::controller_process::main()
}
