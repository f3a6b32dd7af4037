"""The ranking panel of the discrepancy figures: held-out RMSE of the baseline and every
fitted candidate."""

from __future__ import annotations

from cardiocal.discrepancy.selection import Analysis


def plot_ranking(axis, analysis: Analysis) -> None:
    """Horizontal bars of the held-out RMSE (noise SDs) of every fitted entry of
    ``analysis.ranking``: the cause green, the baseline grey, the other candidates blue, each with
    its score-test statistic, likelihood-ratio p-value and BIC; the candidates not fitted (low
    score) named under the axis."""
    entries = [e for e in analysis.ranking if e.get("heldout_rmse") is not None]
    values = [e["heldout_rmse"] for e in entries]
    colours = [
        "tab:green"
        if e["name"] == analysis.cause
        else ("0.4" if e["name"] == "baseline" else "tab:blue")
        for e in entries
    ]
    axis.barh([e["name"] for e in entries], values, color=colours)
    for k, e in enumerate(entries):
        note = (
            ""
            if e["name"] == "baseline"
            else f"  score {e['score']:.3g}, LRT p = {e['lrt_p_value']:.2g}, BIC {e['bic']:.6g}"
        )
        axis.text(values[k], k, f" {values[k]:.3g}{note}", va="center", fontsize=8)
    unfitted = [e["name"] for e in analysis.ranking if not e.get("fitted")]
    axis.set_xlabel(
        "held-out RMSE (noise SDs)"
        + (f"; not fitted (low score): {', '.join(unfitted)}" if unfitted else "")
    )
    axis.set_xlim(0, 1.6 * max(values))
    axis.invert_yaxis()
