pub fn run(_c:&super::Context,_a:&crate::args::AnalyzeArgs)->anyhow::Result<()>{anyhow::bail!("todo")}
