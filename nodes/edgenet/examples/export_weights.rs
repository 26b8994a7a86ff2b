//! `cargo run --release -p relievo-nodes-edgenet --example export_weights -- CHECKPOINT_DIR OUT.bpk`
//! Writes the shipped form (f16 inference generator) of a `relievo train-edges` checkpoint.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        eprintln!("usage: export_weights CHECKPOINT_DIR OUT.bpk");
        std::process::exit(2);
    }
    let t = relievo_nodes_edgenet::Trainer::resume(args[1].as_ref()).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    t.save_generator(args[2].as_ref()).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    println!("step {} -> {}", t.state.step, args[2]);
}
