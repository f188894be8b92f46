"""A quick run in five lines: the midship bending moment of the paper's barge in a regular
head wave as long as the hull, co-simulated and in the frequency domain."""
import hydroelastic

run = hydroelastic.run("paper_barge", "modal", lambda_over_L=1.0)
mid = hydroelastic.load_case("paper_barge").midship_section
print(f"midship VBM {run.amplitudes['M'][mid]:.4e} N m (FD {run.reference['M'][mid]:.4e})")
