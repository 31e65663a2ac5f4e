fn main() {
    std::process::exit(nsbsim::cli::main());
}
