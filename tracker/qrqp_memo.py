"""One factorisation less per QP: a memo for the KKT matrix in CasADi's generated qrqp.

Within one qrqp solve the KKT matrix is assembled from H, A (fixed during the solve) and the
active set only, and qrqp factorises it again at every iteration, also when the active set
did not change. Warm-started from the shifted active set, an RTI QP mostly ends after one
iteration whose second factorisation repeats the first, bit for bit. :func:`patch` adds a
check of the active set before ``casadi_qr`` in the generated source; the factors are then
the same numbers, so the solution is too (the equality tests compare inputs bit for bit).

The patch edits three exact fragments of CasADi's qrqp runtime; when a CasADi version
changes any of them, the source is left as it is (correct, one factorisation slower).
"""

from __future__ import annotations

_FACTORIZE = """  casadi_qrqp_kkt(d);
  casadi_qr(p->sp_kkt, d->nz_kkt, d->w, p->sp_v, d->nz_v, p->sp_r,
            d->nz_r, d->beta, p->prinv, p->pc);
  d->sing = casadi_qr_singular(&d->mina, &d->imina, d->nz_r, p->sp_r, p->pc, 1e-12);"""
_FACTORIZE_MEMO = """  casadi_qrqp_kkt(d);
  if (!semipark_kkt_same(d))
    casadi_qr(p->sp_kkt, d->nz_kkt, d->w, p->sp_v, d->nz_v, p->sp_r,
              d->nz_r, d->beta, p->prinv, p->pc);
  d->sing = casadi_qr_singular(&d->mina, &d->imina, d->nz_r, p->sp_r, p->pc, 1e-12);"""
_SINGULAR = """    casadi_qr(p->sp_kkt, d->nz_kkt, d->w, p->sp_v, d->nz_v, p->sp_r, d->nz_r,
              d->beta, p->prinv, p->pc);
    nk = casadi_qr_singular(0, 0, d->nz_r, p->sp_r, p->pc, 1e-12);"""
_SINGULAR_MEMO = """    casadi_qr(p->sp_kkt, d->nz_kkt, d->w, p->sp_v, d->nz_v, p->sp_r, d->nz_r,
              d->beta, p->prinv, p->pc);
    semipark_kkt_valid = 0; /* the factors now belong to another matrix */
    nk = casadi_qr_singular(0, 0, d->nz_r, p->sp_r, p->pc, 1e-12);"""
_RESET = """int casadi_qrqp_reset(struct casadi_qrqp_data* d) {
  casadi_int i;
  const struct casadi_qrqp_prob* p = d->prob;
"""
_MEMO = """/* semipark: within one QP solve the KKT matrix depends only on the active set (H and A
 * are fixed); a factorisation of an unchanged active set is not repeated. Static state:
 * not reentrant. */
#define SEMIPARK_KKT_MAX {nz}
static int semipark_kkt_valid = 0;
static char semipark_kkt_pattern[SEMIPARK_KKT_MAX];
static int semipark_kkt_same(const struct casadi_qrqp_data* d) {{
  casadi_int i, nz = d->prob->qp->nz;
  int same = semipark_kkt_valid;
  if (nz > SEMIPARK_KKT_MAX) return 0;
  for (i = 0; i < nz; ++i) {{
    char active = d->lam[i] != 0;
    if (semipark_kkt_pattern[i] != active) {{
      same = 0;
      semipark_kkt_pattern[i] = active;
    }}
  }}
  semipark_kkt_valid = 1;
  return same;
}}
"""


def patch(source: str, nz: int) -> tuple[str, bool]:
    """``source`` with the KKT memo for QPs of up to ``nz`` variables plus constraints, and
    whether it was applied (all three fragments found exactly once)."""
    if not all(source.count(frag) == 1 for frag in (_FACTORIZE, _SINGULAR, _RESET)):
        return source, False
    out = source.replace(_FACTORIZE, _FACTORIZE_MEMO).replace(_SINGULAR, _SINGULAR_MEMO)
    out = out.replace(_RESET, _MEMO.format(nz=int(nz)) + _RESET
                      + "  semipark_kkt_valid = 0; /* a new solve: new H and A */\n")
    return out, True
