/* Unit tests of the HDF5 io layer: bitwise round trips of tables of several shapes and of attributes, the
   filament attributes, IOReadState's snapshot selection (file:path:k, negative k from the end, /orbit vs
   /trajectory) and its error messages, refusal to overwrite, and the write-to-temporary-then-rename protocol. */
#include <private/filamentimpl.h>
#include <io.h>
#include <unistd.h>
#include <dirent.h>

#include "check.h"

/* Runs a call that must fail with an error whose message contains msg (the handler only returns, prints nothing). */
#define EXPECT_ERROR(msg, call)                                                                                  \
  do {                                                                                                           \
    PetscErrorCode ierr_;                                                                                        \
    char          *spec_ = NULL;                                                                                 \
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL));                                             \
    ierr_ = (call);                                                                                              \
    PetscCall(PetscPopErrorHandler());                                                                           \
    if (ierr_) PetscCall(PetscErrorMessage(ierr_, NULL, &spec_));                                                \
    CHECK(ierr_ &&spec_ &&strstr(spec_, msg), "%s: expected an error with \"%s\", got code %d message \"%s\"\n", \
          #call, msg, (int)ierr_, spec_ ? spec_ : "(none)");                                                     \
    if (ierr_ && spec_ && strstr(spec_, msg))                                                                    \
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "error path ok: %s\n    -> \"%s\"\n", #call, spec_));               \
  } while (0)

static PetscBool Exists(const char *path)
{
  return access(path, F_OK) == 0 ? PETSC_TRUE : PETSC_FALSE;
}

/* Number of entries in the working directory that start with prefix and contain ".tmp." */
static PetscInt CountTemporaries(const char *prefix)
{
  DIR           *d = opendir(".");
  struct dirent *e;
  PetscInt       n = 0;

  if (!d) return -1;
  while ((e = readdir(d)))
    if (!strncmp(e->d_name, prefix, strlen(prefix)) && strstr(e->d_name, ".tmp.")) n++;
  closedir(d);
  return n;
}

/* Values that exercise every bit: signs, -0, subnormals, extremes, non-terminating fractions. */
static void Fill(PetscInt n, PetscInt seed, PetscReal x[])
{
  const PetscReal special[] = {
      0.0,     -0.0, 1.0 / 3, -PETSC_PI, 4.9406564584124654e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
      -1e-300, 0.1};
  for (PetscInt i = 0; i < n; i++)
    x[i] = (i + seed) % 4 == 0
               ? special[(i + seed) % 9]
               : PetscSinReal(1.0 + 0.37 * i + seed) * PetscPowReal(10.0, (PetscReal)((i * 7 + seed) % 21 - 10));
}

static PetscErrorCode TestTables(void)
{
  const char    *path        = "test_io_tables.h5";
  const PetscInt shapes[][3] = {
    {1,  1,  1},
    {3,  1,  1},
    {1,  5,  2},
    {5,  7,  2},
    {4,  12, 3},
    {17, 30, 1},
  };
  const PetscInt ns = sizeof(shapes) / sizeof(shapes[0]);
  IOFile         f;
  char           tmpname[PETSC_MAX_PATH_LEN + 32], name[32];
  PetscReal      x, one = 1.0 / 3, *dd = NULL;
  PetscInt       dr, dc;

  PetscFunctionBeginUser;
  (void)remove(path);
  PetscCall(IOFileCreate(path, PETSC_FALSE, &f));
  PetscCall(PetscSNPrintf(tmpname, sizeof(tmpname), "%s.tmp.%d", path, (int)getpid()));
  CHECK(!Exists(path) && Exists(tmpname), "while writing, %s must not exist and %s must (got %d %d)\n", path, tmpname,
        (int)Exists(path), (int)Exists(tmpname));
  for (PetscInt s = 0; s < ns; s++) {
    const PetscInt rows = shapes[s][0], cols = shapes[s][1], bs = shapes[s][2], n = rows * cols * bs;
    PetscReal     *a;
    PetscCall(PetscMalloc1(n, &a));
    Fill(n, s, a);
    PetscCall(PetscSNPrintf(name, sizeof(name), "t%d", (int)s));
    PetscCall(IOWriteTable(f, s % 2 ? "/odd" : "/even", name, rows, cols, bs, a));
    PetscCall(PetscFree(a));
  }
  PetscCall(IOWriteAttributeReal(f, "/even", "third", one));
  PetscCall(IOWriteAttributeReal(f, "/even/t0", "tiny", 4.9406564584124654e-324));
  PetscCall(IOWriteAttributeInt(f, "/odd", "answer", -42));
  PetscCall(IOWriteAttributeString(f, "/odd", "label", "orbit p = 2, mu = 0.84e6"));
  PetscCall(IOFileCommit(&f));
  CHECK(Exists(path) && !Exists(tmpname), "after commit, %s must exist and %s must not (got %d %d)\n", path, tmpname,
        (int)Exists(path), (int)Exists(tmpname));

  for (PetscInt s = 0; s < ns; s++) {
    const PetscInt rows = shapes[s][0], cols = shapes[s][1], bs = shapes[s][2], n = rows * cols * bs;
    PetscInt       r, c;
    PetscReal     *a, *b;
    PetscCall(PetscMalloc1(n, &a));
    Fill(n, s, a);
    PetscCall(PetscSNPrintf(name, sizeof(name), "t%d", (int)s));
    PetscCall(IOReadTable(path, s % 2 ? "/odd" : "/even", name, &r, &c, &b));
    CHECK(r == rows && c == cols * bs, "table %s: read shape %d x %d, wrote %d x %d (x %d)\n", name, (int)r, (int)c,
          (int)rows, (int)cols, (int)bs);
    if (r == rows && c == cols * bs) {
      CHECK(!memcmp(a, b, n * sizeof(PetscReal)), "table %s (%d x %d x %d): round trip not bitwise\n", name, (int)rows,
            (int)cols, (int)bs);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "table %s %3d x %2d x %d: round trip %s\n", name, (int)rows, (int)cols,
                            (int)bs, memcmp(a, b, n * sizeof(PetscReal)) ? "DIFFERS" : "bitwise identical"));
    }
    PetscCall(PetscFree(a));
    PetscCall(PetscFree(b));
  }
  { /* attributes */
    PetscViewer v;
    PetscInt    i;
    char       *str = NULL;
    PetscCall(IOReadAttributeReal(path, "/even", "third", &x));
    CHECK(!memcmp(&x, &one, sizeof(x)), "real attribute: read %.17g, wrote %.17g\n", (double)x, (double)one);
    PetscCall(IOReadAttributeReal(path, "/even/t0", "tiny", &x));
    CHECK(x == 4.9406564584124654e-324, "subnormal attribute: read %g\n", (double)x);
    PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, path, FILE_MODE_READ, &v));
    PetscCall(PetscViewerHDF5ReadAttribute(v, "/odd", "answer", PETSC_INT, NULL, &i));
    PetscCall(PetscViewerHDF5ReadAttribute(v, "/odd", "label", PETSC_STRING, NULL, &str));
    PetscCall(PetscViewerDestroy(&v));
    CHECK(i == -42, "int attribute: read %d, wrote -42\n", (int)i);
    CHECK(str && !strcmp(str, "orbit p = 2, mu = 0.84e6"), "string attribute: read \"%s\"\n", str ? str : "(null)");
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "attributes: real %.17g, int %d, string \"%s\"\n", (double)one, (int)i,
                          str ? str : "(null)"));
    PetscCall(PetscFree(str));
  }
  EXPECT_ERROR("no attribute missing on /even", IOReadAttributeReal(path, "/even", "missing", &x));
  EXPECT_ERROR("no dataset /even/nothere (not a file written by orbitfind, orbitevolve or orbitcont?)",
               IOReadTable(path, "/even", "nothere", &dr, &dc, &dd));
  EXPECT_ERROR("cannot read file test_io_absent.h5 (missing or unreadable)",
               IOReadTable("test_io_absent.h5", "/even", "t0", &dr, &dc, &dd));
  (void)remove(path);
  PetscFunctionReturn(0);
}

/* Refuses an existing file without overwrite (and leaves it untouched); replaces it with overwrite; a discarded or
   refused file leaves no temporary behind; non-finite data are refused. */
static PetscErrorCode TestCreateProtocol(void)
{
  const char *path = "test_io_exists.h5";
  IOFile      f;
  PetscReal   a[4] = {1, 2, 3, 4}, b[4] = {5, 6, 7, 8}, *r;
  PetscInt    rows, cols;
  char        before[4096], after[4096];
  size_t      nb = 0, na = 0;
  FILE       *fp;

  PetscFunctionBeginUser;
  (void)remove(path);
  PetscCall(IOFileCreate(path, PETSC_FALSE, &f));
  PetscCall(IOWriteTable(f, "/g", "x", 2, 2, 1, a));
  PetscCall(IOFileCommit(&f));
  fp = fopen(path, "rb");
  if (fp) {
    nb = fread(before, 1, sizeof(before), fp);
    fclose(fp);
  }
  EXPECT_ERROR("-o test_io_exists.h5: the file exists; pass -o_overwrite to replace it",
               IOFileCreate(path, PETSC_FALSE, &f));
  fp = fopen(path, "rb");
  if (fp) {
    na = fread(after, 1, sizeof(after), fp);
    fclose(fp);
  }
  CHECK(nb > 0 && nb == na && !memcmp(before, after, nb), "refused IOFileCreate changed the existing file\n");
  EXPECT_ERROR("-o: an output file name is required", IOFileCreate("", PETSC_FALSE, &f));

  PetscCall(IOFileCreate(path, PETSC_TRUE, &f));
  PetscCall(IOWriteTable(f, "/g", "x", 1, 4, 1, b));
  PetscCall(IOFileCommit(&f));
  PetscCall(IOReadTable(path, "/g", "x", &rows, &cols, &r));
  CHECK(rows == 1 && cols == 4 && !memcmp(r, b, sizeof(b)), "overwrite: file not replaced (rows %d cols %d)\n",
        (int)rows, (int)cols);
  PetscCall(PetscPrintf(PETSC_COMM_SELF, "overwrite: replaced table has %d x %d values, first %g (expected 1 x 4, 5)\n",
                        (int)rows, (int)cols, (double)r[0]));
  PetscCall(PetscFree(r));

  { /* non-finite data are refused; the partly written file is discarded without trace */
    const char *p2   = "test_io_nan.h5";
    PetscReal   c[6] = {0, 1, 2, 3, 4, 5};
    c[4]             = PETSC_MAX_REAL * 10; /* inf */
    (void)remove(p2);
    PetscCall(IOFileCreate(p2, PETSC_FALSE, &f));
    EXPECT_ERROR("refusing to write non-finite values to /g/y (row 2)", IOWriteTable(f, "/g", "y", 3, 2, 1, c));
    PetscCall(IOFileDiscard(&f));
    CHECK(!Exists(p2) && f == NULL, "discard: %s exists (%d) or handle not cleared\n", p2, (int)Exists(p2));
  }
  {
    PetscInt ntmp = CountTemporaries("test_io_");
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "temporaries left in the working directory: %d (must be 0)\n", (int)ntmp));
    CHECK(ntmp == 0, "%d temporary files test_io_*.tmp.* left behind\n", (int)ntmp);
  }
  (void)remove(path);
  PetscFunctionReturn(0);
}

/* A trajectory file (3 snapshots) and an orbit file (2 states) written as orbitevolve/orbitfind do; IOReadState picks
   rows by file:path[:k] with negative k from the end, returns the snapshot time, and checks N and dim. */
static PetscErrorCode TestReadState(void)
{
  const char    *traj = "test_io_traj.h5", *orb = "test_io_orbit.h5", *other = "test_io_other.h5";
  const PetscInt N = 12, dim = 2, n = N * dim, rows = 3;
  Filament       fil, fil8;
  IOFile         f;
  PetscReal      pos[3 * 24], time[3] = {0, 4.1887902047863905, 8.377580409572781}, R[24], t;
  char           group[32], spec[PETSC_MAX_PATH_LEN];
  PetscInt       dr2, dc2;
  PetscReal     *dd2 = NULL;

  PetscFunctionBeginUser;
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &fil));
  PetscCall(FilamentSetBeads(fil, N, dim));
  PetscCall(FilamentSetUp(fil));
  PetscCall(FilamentCreate(PETSC_COMM_SELF, &fil8));
  PetscCall(FilamentSetBeads(fil8, 8, dim));
  PetscCall(FilamentSetUp(fil8));
  Fill(rows * n, 3, pos);
  (void)remove(traj);
  (void)remove(orb);
  (void)remove(other);
  PetscCall(IOFileCreate(traj, PETSC_FALSE, &f));
  PetscCall(IOWriteTable(f, "/trajectory", "time", rows, 1, 1, time));
  PetscCall(IOWriteTable(f, "/trajectory", "positions", rows, N, dim, pos));
  PetscCall(IOWriteFilament(f, "/trajectory", fil));
  PetscCall(IOFileCommit(&f));
  PetscCall(IOFileCreate(orb, PETSC_FALSE, &f));
  PetscCall(IOWriteTable(f, "/orbit", "positions", 2, N, dim, pos + n));
  PetscCall(IOWriteFilament(f, "/orbit", fil));
  PetscCall(IOFileCommit(&f));
  PetscCall(IOFileCreate(other, PETSC_FALSE, &f));
  PetscCall(IOWriteTable(f, "/something", "positions", 1, N, dim, pos));
  PetscCall(IOFileCommit(&f));

  { /* filament attributes */
    PetscReal mu, sigma, period;
    PetscCall(IOReadAttributeReal(traj, "/trajectory", "mu", &mu));
    PetscCall(IOReadAttributeReal(traj, "/trajectory", "sigma", &sigma));
    PetscCall(IOReadAttributeReal(traj, "/trajectory", "period", &period));
    CHECK(mu == fil->mu && sigma == fil->sigma && period == 2 * PETSC_PI / fil->sigma,
          "filament attributes: mu %g sigma %g period %g\n", (double)mu, (double)sigma, (double)period);
  }
  { /* k = default (last), 0, 1, 2, -1, -2, -3 */
    const char    *suffix[] = {"", ":0", ":1", ":2", ":-1", ":-2", ":-3"};
    const PetscInt expect[] = {2, 0, 1, 2, 2, 1, 0};
    for (PetscInt c = 0; c < 7; c++) {
      PetscCall(PetscSNPrintf(spec, sizeof(spec), "%s%s", traj, suffix[c]));
      PetscCall(IOReadState(fil, spec, R, &t, group, sizeof(group)));
      CHECK(!memcmp(R, &pos[expect[c] * n], n * sizeof(PetscReal)) && t == time[expect[c]] &&
                !strcmp(group, "/trajectory"),
            "IOReadState(%s): not snapshot %d (t = %g, group %s)\n", spec, (int)expect[c], (double)t, group);
      PetscCall(PetscPrintf(PETSC_COMM_SELF, "IOReadState(%-22s) -> group %s, t = %.6f, positions %s snapshot %d\n",
                            spec, group, (double)t,
                            memcmp(R, &pos[expect[c] * n], n * sizeof(PetscReal)) ? "DIFFER from" : "bitwise equal to",
                            (int)expect[c]));
    }
  }
  { /* orbit files: default is the first state, time 0 */
    const char    *suffix[] = {"", ":1", ":-1", ":-2"};
    const PetscInt expect[] = {0, 1, 1, 0};
    for (PetscInt c = 0; c < 4; c++) {
      PetscCall(PetscSNPrintf(spec, sizeof(spec), "%s%s", orb, suffix[c]));
      t = -1;
      PetscCall(IOReadState(fil, spec, R, &t, group, sizeof(group)));
      CHECK(!memcmp(R, &pos[(1 + expect[c]) * n], n * sizeof(PetscReal)) && t == 0 && !strcmp(group, "/orbit"),
            "IOReadState(%s): not orbit state %d (t = %g, group %s)\n", spec, (int)expect[c], (double)t, group);
      PetscCall(PetscPrintf(
          PETSC_COMM_SELF, "IOReadState(%-22s) -> group %s, t = %.1f, positions %s orbit state %d\n", spec, group,
          (double)t, memcmp(R, &pos[(1 + expect[c]) * n], n * sizeof(PetscReal)) ? "DIFFER from" : "bitwise equal to",
          (int)expect[c]));
    }
    PetscCall(IOReadState(fil, orb, R, NULL, NULL, 0)); /* optional outputs */
  }
  PetscCall(PetscSNPrintf(spec, sizeof(spec), "%s:3", traj));
  EXPECT_ERROR("file:test_io_traj.h5:3: snapshot 3 out of range [-3, 3)", IOReadState(fil, spec, R, &t, NULL, 0));
  PetscCall(PetscSNPrintf(spec, sizeof(spec), "%s:-4", traj));
  /* the message names k + rows (-1) rather than the -4 asked for (reported); check what must hold either way */
  EXPECT_ERROR("file:test_io_traj.h5:-4: snapshot ", IOReadState(fil, spec, R, &t, NULL, 0));
  EXPECT_ERROR("snapshot -4 out of range [-3, 3)", IOReadState(fil, spec, R, &t, NULL, 0));
  PetscCall(PetscSNPrintf(spec, sizeof(spec), "%s:last", traj));
  EXPECT_ERROR("file:test_io_traj.h5:last: the snapshot after ':' must be an integer",
               IOReadState(fil, spec, R, &t, NULL, 0));
  EXPECT_ERROR("test_io_traj.h5 has N = 12, dim = 2 but this run has -N 8 -dim 2: pass the file's -N/-dim",
               IOReadState(fil8, traj, R, &t, NULL, 0));
  EXPECT_ERROR("cannot read file test_io_absent.h5 (missing or unreadable)",
               IOReadState(fil, "test_io_absent.h5", R, &t, NULL, 0));
  EXPECT_ERROR(
      "test_io_other.h5: none of /orbit, /trajectory, /branch found: not an orbitfind, orbitevolve or orbitcont file",
      IOReadState(fil, other, R, &t, NULL, 0));
  { /* a trajectory group with the right N and dim but without positions, or without its N attribute */
    const char *nopos = "test_io_nopos.h5", *noattr = "test_io_noattr.h5";
    (void)remove(nopos);
    (void)remove(noattr);
    PetscCall(IOFileCreate(nopos, PETSC_FALSE, &f));
    PetscCall(IOWriteTable(f, "/trajectory", "time", rows, 1, 1, time));
    PetscCall(IOWriteFilament(f, "/trajectory", fil));
    PetscCall(IOFileCommit(&f));
    EXPECT_ERROR("test_io_nopos.h5: no dataset /trajectory/positions (not a file written by orbitfind, orbitevolve or "
                 "orbitcont?)",
                 IOReadState(fil, nopos, R, &t, NULL, 0));
    PetscCall(IOFileCreate(noattr, PETSC_FALSE, &f));
    PetscCall(IOWriteTable(f, "/trajectory", "positions", rows, N, dim, pos));
    PetscCall(IOFileCommit(&f));
    EXPECT_ERROR("test_io_noattr.h5: no attribute N on /trajectory", IOReadState(fil, noattr, R, &t, NULL, 0));
    (void)remove(nopos);
    (void)remove(noattr);
  }
  { /* a file that is not HDF5, and a valid one cut to half its size */
    const char *junk = "test_io_junk.h5", *cut = "test_io_cut.h5";
    FILE       *fp   = fopen(junk, "w");
    char        buf[1 << 15];
    size_t      nb;
    CHECK(fp && fputs("not HDF5\n", fp) >= 0 && fclose(fp) == 0, "cannot write %s\n", junk);
    EXPECT_ERROR("test_io_junk.h5: not an HDF5 file", IOReadState(fil, junk, R, &t, NULL, 0));
    EXPECT_ERROR("test_io_junk.h5: not an HDF5 file", IOReadTable(junk, "/trajectory", "time", &dr2, &dc2, &dd2));
    fp = fopen(traj, "rb");
    nb = fp ? fread(buf, 1, sizeof(buf), fp) : 0;
    if (fp) (void)fclose(fp);
    CHECK(nb > 0 && nb < sizeof(buf), "%s: unexpected size %zu\n", traj, nb);
    fp = fopen(cut, "wb");
    CHECK(fp && fwrite(buf, 1, nb / 2, fp) == nb / 2 && fclose(fp) == 0, "cannot write %s\n", cut);
    EXPECT_ERROR("test_io_cut.h5: a damaged or truncated HDF5 file (HDF5 cannot open it)",
                 IOReadState(fil, cut, R, &t, NULL, 0));
    (void)remove(junk);
    (void)remove(cut);
  }
  (void)remove(traj);
  (void)remove(orb);
  (void)remove(other);
  PetscCall(FilamentDestroy(&fil));
  PetscCall(FilamentDestroy(&fil8));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv)
{
  PetscFunctionBeginUser;
  PetscCall(PetscInitialize(&argc, &argv, NULL, NULL));
  PetscCall(TestTables());
  PetscCall(TestCreateProtocol());
  PetscCall(TestReadState());
  if (failures) PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_io: %d FAILURES\n", (int)failures));
  else PetscCall(PetscPrintf(PETSC_COMM_SELF, "test_io: all checks passed\n"));
  PetscCall(PetscFinalize());
  return failures ? 1 : 0;
}
