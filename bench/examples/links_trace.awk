# Summarises the per-iteration log of `links_trace` (TRACE=1, stderr):
#   TRACE=1 cargo run --release -p horizon-bench --example links_trace -- VARIANTS 2>trace.txt
#   awk -f bench/examples/links_trace.awk trace.txt
# Per solve: iterations logged, of which restoration ('r'), with δw > 0
# (inertia corrected), with primal step α < 1 and α < 0.1, the number of
# μ changes, the first iteration at μ = μ_min (9.1e-08 for tolerance 1e-6),
# and the iterations spent at each μ value.
function flush() {
  if (name == "") return
  seg = seg sprintf("%s:%d", mu_prev, run)
  printf "%-52s iters %4d resto %3d dw>0 %4d a<1 %4d a<0.1 %4d mu_changes %2d first_mu_min %4s | %s\n", name, it, r, dw, a1, a01, mc, (fmm == "" ? "-" : fmm), seg
}
/^# n=/ { flush(); name = substr($0, 3); it = r = dw = a1 = a01 = mc = 0; fmm = ""; mu_prev = ""; run = 0; seg = ""; next }
/ f=/ {
  it++
  if ($1 ~ /r$/) r++
  for (i = 1; i <= NF; i++) {
    if ($i ~ /^μ=/) { mu = $i; sub(/^μ=/, "", mu) }
    if ($i ~ /^δw=/) { d = $i; sub(/^δw=/, "", d); d += 0 }
    if ($i ~ /^α=/) { t = $i; sub(/^α=/, "", t); split(t, aa, "/"); a = aa[1] + 0 }
  }
  if (d > 0) dw++
  if (a < 1) a1++
  if (a < 0.1) a01++
  if (mu != mu_prev) {
    if (mu_prev != "") { mc++; seg = seg sprintf("%s:%d ", mu_prev, run) }
    mu_prev = mu; run = 0
  }
  run++
  if (fmm == "" && mu + 0 <= 9.2e-8) fmm = it
}
END { flush() }
