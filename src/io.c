/* io: HDF5 output and input through PetscViewerHDF5. Tables are written one row per viewer time step, so
   a (rows x N x dim) dataset is rows VecView calls of a Vec with block size dim; the row count is stored
   as the attribute "rows" because the 3.18 viewer cannot report the number of time steps of a dataset. */
#include <petscvec.h>
#include <io.h>
#include <petsclayouthdf5.h>
#include <private/filamentimpl.h>
#include <unistd.h>
#include <stdio.h>

struct _p_IOFile {
  PetscViewer v;
  char        path[PETSC_MAX_PATH_LEN], tmp[PETSC_MAX_PATH_LEN + 32];
};

PetscErrorCode IOFileCreate(const char *path, PetscBool overwrite, IOFile *file)
{
  IOFile    f;
  PetscBool exists;

  PetscFunctionBeginUser;
  PetscCheck(path && path[0], PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "-o: an output file name is required");
  PetscCall(PetscTestFile(path, '\0', &exists));
  PetscCheck(!exists || overwrite, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "-o %s: the file exists; pass -o_overwrite to replace it", path);
  PetscCall(PetscCalloc1(1, &f));
  PetscCall(PetscStrncpy(f->path, path, sizeof(f->path)));
  PetscCall(PetscSNPrintf(f->tmp, sizeof(f->tmp), "%s.tmp.%d", path, (int)getpid()));
  PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, f->tmp, FILE_MODE_WRITE, &f->v));
  *file = f;
  PetscFunctionReturn(0);
}

PetscErrorCode IOFileCommit(IOFile *file)
{
  IOFile f = *file;

  PetscFunctionBeginUser;
  PetscCall(PetscViewerDestroy(&f->v));
  PetscCheck(rename(f->tmp, f->path) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "cannot rename %s to %s", f->tmp, f->path);
  PetscCall(PetscFree(f));
  *file = NULL;
  PetscFunctionReturn(0);
}

PetscErrorCode IOFileDiscard(IOFile *file)
{
  IOFile f = *file;

  PetscFunctionBeginUser;
  if (!f) PetscFunctionReturn(0);
  PetscCall(PetscViewerDestroy(&f->v));
  (void)remove(f->tmp);
  PetscCall(PetscFree(f));
  *file = NULL;
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteTable(IOFile f, const char *group, const char *name, PetscInt rows, PetscInt cols, PetscInt bs, const PetscReal data[])
{
  Vec  row;
  char obj[PETSC_MAX_PATH_LEN];

  PetscFunctionBeginUser;
  for (PetscInt k = 0; k < rows * cols * bs; k++)
    PetscCheck(!PetscIsInfOrNanReal(data[k]), PETSC_COMM_SELF, PETSC_ERR_FP, "refusing to write non-finite values to %s/%s (row %" PetscInt_FMT ")", group, name, k / (cols * bs));
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, cols * bs, &row));
  PetscCall(VecSetBlockSize(row, bs));
  PetscCall(PetscObjectSetName((PetscObject)row, name));
  PetscCall(PetscViewerHDF5PushGroup(f->v, group));
  PetscCall(PetscViewerHDF5PushTimestepping(f->v));
  for (PetscInt k = 0; k < rows; k++) {
    PetscScalar *a;
    PetscCall(VecGetArrayWrite(row, &a));
    PetscCall(PetscArraycpy(a, &data[k * cols * bs], cols * bs));
    PetscCall(VecRestoreArrayWrite(row, &a));
    PetscCall(PetscViewerHDF5SetTimestep(f->v, k));
    PetscCall(VecView(row, f->v));
  }
  PetscCall(PetscViewerHDF5PopTimestepping(f->v));
  PetscCall(PetscViewerHDF5PopGroup(f->v));
  PetscCall(VecDestroy(&row));
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/%s", group, name));
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, "rows", PETSC_INT, &rows));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteAttributeReal(IOFile f, const char *obj, const char *name, PetscReal x)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, name, PETSC_REAL, &x));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteAttributeInt(IOFile f, const char *obj, const char *name, PetscInt x)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, name, PETSC_INT, &x));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteAttributeString(IOFile f, const char *obj, const char *name, const char *s)
{
  PetscFunctionBeginUser;
  PetscCall(PetscViewerHDF5WriteAttribute(f->v, obj, name, PETSC_STRING, s));
  PetscFunctionReturn(0);
}

PetscErrorCode IOWriteFilament(IOFile f, const char *group, Filament fil)
{
  PetscFunctionBeginUser;
  PetscCall(IOWriteAttributeInt(f, group, "N", fil->N));
  PetscCall(IOWriteAttributeInt(f, group, "dim", fil->dim));
  PetscCall(IOWriteAttributeReal(f, group, "mu", fil->mu));
  PetscCall(IOWriteAttributeReal(f, group, "sigma", fil->sigma));
  PetscCall(IOWriteAttributeReal(f, group, "K", fil->K));
  PetscCall(IOWriteAttributeReal(f, group, "d_over_a", fil->d_over_a));
  PetscCall(IOWriteAttributeReal(f, group, "init_angle_degrees", fil->init_angle * 180 / PETSC_PI));
  PetscCall(IOWriteAttributeReal(f, group, "period", 2 * PETSC_PI / fil->sigma));
  PetscCall(IOWriteAttributeString(f, group, "flow", FilamentFlows[fil->flow]));
  PetscCall(IOWriteAttributeString(f, group, "hydro", FilamentHydros[fil->hydro]));
  PetscCall(IOWriteAttributeString(f, group, "units", "L = 1, time 1/S, 8 pi eta = 1"));
  PetscFunctionReturn(0);
}

static PetscErrorCode OpenRead(const char *path, PetscViewer *v)
{
  PetscBool exists;

  PetscFunctionBeginUser;
  PetscCall(PetscTestFile(path, 'r', &exists));
  PetscCheck(exists, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "cannot read file %s (missing or unreadable)", path);
  PetscCall(PetscViewerHDF5Open(PETSC_COMM_SELF, path, FILE_MODE_READ, v));
  PetscFunctionReturn(0);
}

PetscErrorCode IOReadAttributeReal(const char *path, const char *obj, const char *name, PetscReal *x)
{
  PetscViewer v;
  PetscBool   has;

  PetscFunctionBeginUser;
  PetscCall(OpenRead(path, &v));
  PetscCall(PetscViewerHDF5HasAttribute(v, obj, name, &has));
  PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: no attribute %s on %s", path, name, obj);
  PetscCall(PetscViewerHDF5ReadAttribute(v, obj, name, PETSC_REAL, NULL, x));
  PetscCall(PetscViewerDestroy(&v));
  PetscFunctionReturn(0);
}

/* Reads a whole table written by IOWriteTable(); *cols counts scalars per row (columns times block size). */
PetscErrorCode IOReadTable(const char *path, const char *group, const char *name, PetscInt *rows, PetscInt *cols, PetscReal **data)
{
  PetscViewer v;
  PetscBool   has;
  char        obj[PETSC_MAX_PATH_LEN];
  PetscInt    bs, len;
  Vec         row;

  PetscFunctionBeginUser;
  PetscCall(OpenRead(path, &v));
  PetscCall(PetscSNPrintf(obj, sizeof(obj), "%s/%s", group, name));
  PetscCall(PetscViewerHDF5HasDataset(v, obj, &has));
  PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: no dataset %s (not a file written by orbitfind/orbitevolve?)", path, obj);
  PetscCall(PetscViewerHDF5ReadAttribute(v, obj, "rows", PETSC_INT, NULL, rows));
  PetscCall(PetscViewerHDF5PushGroup(v, group));
  PetscCall(PetscViewerHDF5PushTimestepping(v));
  PetscCall(PetscViewerHDF5SetTimestep(v, 0));
  PetscCall(PetscViewerHDF5ReadSizes(v, name, &bs, &len));
  *cols = len;
  PetscCall(VecCreateSeq(PETSC_COMM_SELF, len, &row));
  PetscCall(VecSetBlockSize(row, bs));
  PetscCall(PetscObjectSetName((PetscObject)row, name));
  PetscCall(PetscMalloc1(*rows * len, data));
  for (PetscInt k = 0; k < *rows; k++) {
    const PetscScalar *a;
    PetscCall(PetscViewerHDF5SetTimestep(v, k));
    PetscCall(VecLoad(row, v));
    PetscCall(VecGetArrayRead(row, &a));
    PetscCall(PetscArraycpy(&(*data)[k * len], a, len));
    PetscCall(VecRestoreArrayRead(row, &a));
  }
  PetscCall(VecDestroy(&row));
  PetscCall(PetscViewerHDF5PopTimestepping(v));
  PetscCall(PetscViewerHDF5PopGroup(v));
  PetscCall(PetscViewerDestroy(&v));
  PetscFunctionReturn(0);
}

/* spec = "path[:k]". Finds /orbit, /trajectory or /branch, checks N and dim against the filament, returns row k of
   the positions (default: first orbit state, last trajectory snapshot, last branch point) and its time (0 for orbits
   and branch points). */
PetscErrorCode IOReadState(Filament fil, const char *spec, PetscReal R[], PetscReal *t, char group[], size_t glen)
{
  char        path[PETSC_MAX_PATH_LEN], *colon, grp[32];
  PetscInt    k = PETSC_MIN_INT, rows, cols, Nf, dimf;
  PetscReal  *pos, *times = NULL;
  PetscViewer v;
  PetscBool   has;

  PetscFunctionBeginUser;
  PetscCall(PetscStrncpy(path, spec, sizeof(path)));
  colon = strrchr(path, ':');
  if (colon) {
    char *end;
    long  val = strtol(colon + 1, &end, 10);
    PetscCheck(*end == '\0' && end != colon + 1, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "file:%s: the snapshot after ':' must be an integer", spec);
    k      = (PetscInt)val;
    *colon = '\0';
  }
  PetscCall(OpenRead(path, &v));
  { /* the first of the groups that hold positions per row: an orbit's states, a trajectory's snapshots, a branch's points */
    const char *groups[] = {"/orbit", "/trajectory", "/branch"};
    has                  = PETSC_FALSE;
    for (PetscInt g = 0; g < 3 && !has; g++) {
      PetscCall(PetscViewerHDF5HasGroup(v, groups[g], &has));
      if (has) PetscCall(PetscStrncpy(grp, groups[g], sizeof(grp)));
    }
    PetscCheck(has, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: none of /orbit, /trajectory, /branch found: not an orbitfind, orbitevolve or orbitcont file", path);
  }
  PetscCall(PetscViewerHDF5ReadAttribute(v, grp, "N", PETSC_INT, NULL, &Nf));
  PetscCall(PetscViewerHDF5ReadAttribute(v, grp, "dim", PETSC_INT, NULL, &dimf));
  PetscCall(PetscViewerDestroy(&v));
  PetscCheck(Nf == fil->N && dimf == fil->dim, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP, "%s has N = %" PetscInt_FMT ", dim = %" PetscInt_FMT " but this run has -N %" PetscInt_FMT " -dim %" PetscInt_FMT ": pass the file's -N/-dim", path, Nf, dimf, fil->N, fil->dim);
  PetscCall(IOReadTable(path, grp, "positions", &rows, &cols, &pos));
  PetscCheck(cols == fil->N * fil->dim, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: %s/positions has %" PetscInt_FMT " values per row, expected %" PetscInt_FMT, path, grp, cols, fil->N * fil->dim);
  if (k == PETSC_MIN_INT) k = !strcmp(grp, "/orbit") ? 0 : rows - 1;
  PetscCheck(k >= -rows && k < rows, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "file:%s: snapshot %" PetscInt_FMT " out of range [-%" PetscInt_FMT ", %" PetscInt_FMT ")", spec, k, rows, rows);
  if (k < 0) k += rows;
  for (PetscInt i = 0; i < cols; i++) {
    PetscCheck(!PetscIsInfOrNanReal(pos[k * cols + i]), PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "%s: row %" PetscInt_FMT " of %s/positions contains NaN or Inf", path, k, grp);
    R[i] = pos[k * cols + i];
  }
  PetscCall(PetscFree(pos));
  if (t) {
    *t = 0;
    if (!strcmp(grp, "/trajectory")) {
      PetscInt one;
      PetscCall(IOReadTable(path, grp, "time", &rows, &one, &times));
      *t = times[k];
      PetscCall(PetscFree(times));
    }
  }
  if (group) PetscCall(PetscStrncpy(group, grp, glen));
  PetscFunctionReturn(0);
}
