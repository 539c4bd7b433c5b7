/* io: HDF5 files through PETSc's HDF5 viewer. Every file is written under a temporary name and renamed
   when complete; datasets are tables (rows x columns [x dim]) written one row per viewer time step.
   Schema (docs/output.md): /trajectory, /orbit, /floquet groups with the model parameters as attributes.
   Objects: IOFile (one file written at once: IOFileCreate, the writes, IOFileCommit or IOFileDiscard) and IOStream
   (a growing run file flushed in records: IOStreamCreate, IOStreamAddTable, IOStreamAppend / IOStreamEndRecord,
   IOStreamDestroy or IOStreamAbort); each owns its viewer and temporary name. The rest are the programs' helpers:
   error handler, signals, output checks and readers. */
#pragma once
#include <petscviewerhdf5.h>
#include <petscsnes.h>
#include <filament.h>

typedef struct _p_IOFile *IOFile;

PETSC_EXTERN PetscErrorCode IOFileCreate(const char *path, PetscBool overwrite, IOFile *);
PETSC_EXTERN PetscErrorCode IOFileCommit(IOFile *);  /* close and rename onto the final name */
PETSC_EXTERN PetscErrorCode IOFileDiscard(IOFile *); /* close and remove the temporary file */

/* For the programs' main(), after PetscInitialize: an error in what the user gave (an option, an input or output
   file: the PETSC_ERR_ARG_*, PETSC_ERR_FILE_* and PETSC_ERR_USER_INPUT codes) is reported as one line on stderr,
   "<prog>: error: <message>", without the PETSc traceback; other errors keep PETSc's full report. */
PETSC_EXTERN PetscErrorCode IOPushProgramErrorHandler(const char *prog);
/* main() of a program whose body is prog_main (which initializes and finalizes): PETSc calls MPI_Abort() for an
   error that reaches a function named main, with Open MPI's abort banner after the message; an error returned by
   prog_main instead destroys what the program had built (destroy(ctx), where destroy is not NULL), finalizes (fin:
   PetscFinalize or SlepcFinalize, so that -malloc_dump lists nothing) and exits with the error code. ctx is the
   program's context, the struct that holds every object it owns; prog_main gets it too, and its normal end calls
   destroy(ctx) itself. destroy must take objects never created or only partly set up. With several ranks the
   others may wait in a collective call, so there the error still aborts them all (no clean-up, no dump). */
typedef int (*IOProgramFn)(int, char **, void *ctx);
PETSC_EXTERN int IOProgramMain(IOProgramFn prog_main, PetscErrorCode (*destroy)(void *ctx), void *ctx,
                               PetscErrorCode (*fin)(void), int argc, char **argv);

/* SIGINT and SIGTERM set a flag that the programs check at safe points (a Newton iteration, a continuation point,
   a sweep period, an evolution snapshot), where they save what they have and stop; a second signal ends the
   process at once. Installed after PetscInitialize: it replaces PETSc's handler for these two signals only, which
   prints a traceback and aborts, so that a scheduler's time limit (SIGTERM) does not lose the work done. */
PETSC_EXTERN PetscErrorCode IOInstallSignalHandlers(void);
PETSC_EXTERN int            IOInterrupted(void); /* the signal received (0: none) */
PETSC_EXTERN const char    *IOSignalName(int);
/* a KSP convergence test that ends the linear solve at once when a signal came (around the test that was set) */
PETSC_EXTERN PetscErrorCode IOKSPStopOnSignal(KSP);
/* for solves whose caller cannot take an unconverged result as a stop (it would retry or halve its step): a SNES
   monitor and a monitor of its KSP call stop(ctx, signal) at each Newton and linear iteration once a signal came;
   stop returns the error (PETSC_ERR_SIG, its message says what was kept) that ends the solve and the run */
typedef PetscErrorCode (*IOStopFn)(void *ctx, int sig);
PETSC_EXTERN PetscErrorCode IOSNESStopOnSignal(SNES, IOStopFn stop, void *ctx);

/* Checks an output path before any work: its directory exists and takes new files, and the file does not exist
   unless overwrite. opt names the option in the messages ("-o"). */
PETSC_EXTERN PetscErrorCode IOCheckOutput(const char *opt, const char *path, PetscBool overwrite);
/* Writes path through fn (temp + rename). When that fails (disk full, directory gone), the same content goes to a
   fallback file, <name>.fallback-<pid>.h5 in the working directory, else in $TMPDIR or /tmp; the message on stderr
   names it, written[] gets the name of the file written and *fellback says whether it is a fallback. Fails only
   when no place takes the file. */
typedef PetscErrorCode (*IOWriteFn)(IOFile, void *);
PETSC_EXTERN PetscErrorCode IOWriteFile(const char *opt, const char *path, IOWriteFn fn, void *ctx, char written[],
                                        size_t len, PetscBool *fellback);

PETSC_EXTERN PetscErrorCode IOWriteTable(IOFile, const char *group, const char *name, PetscInt rows, PetscInt cols,
                                         PetscInt bs, const PetscReal data[]);
PETSC_EXTERN PetscErrorCode IOWriteAttributeReal(IOFile, const char *obj, const char *name, PetscReal);
PETSC_EXTERN PetscErrorCode IOWriteAttributeInt(IOFile, const char *obj, const char *name, PetscInt);
PETSC_EXTERN PetscErrorCode IOWriteAttributeString(IOFile, const char *obj, const char *name, const char *);
PETSC_EXTERN PetscErrorCode IOWriteFilament(IOFile, const char *group, Filament);

/* Streams: tables that grow by rows, for runs of any length. Rows are buffered in memory (up to bytes per table, at
   least one row) and appended to extendable datasets (the layout of IOWriteTable, read by IOReadTable and IOReadState)
   at IOStreamFlush, which also writes the attributes set since and flushes the file: a killed run leaves a file that is
   valid up to its last flush. The file is written as <path>.tmp.<pid> and renamed onto path at the first flush (the
   file stays open: later flushes go to path). A flush costs O(rows since the last one). A flush that the disk cannot
   take (full, a size limit, a quota) fails before it writes anything, with one message naming opt, the file and the
   rows it keeps; the file stays as the last flush left it (IOStreamAbort then closes it). The rows of a failed flush go
   to a fallback file (named as IOWriteFile's: the same tables holding only those rows, each with the attribute
   first_row, and the stream's attributes), and the message names it. */
typedef struct _p_IOStream *IOStream;
PETSC_EXTERN PetscErrorCode IOStreamCreate(const char *opt, const char *path, size_t bytes, IOStream *);
PETSC_EXTERN PetscErrorCode IOStreamAddTable(IOStream, const char *group, const char *name, PetscInt cols, PetscInt bs,
                                             PetscInt *id);
PETSC_EXTERN PetscErrorCode IOStreamAppend(IOStream, PetscInt id, const PetscReal row[]);
PETSC_EXTERN PetscErrorCode IOStreamPending(IOStream, PetscInt *rows); /* rows buffered in the fullest table */
/* the rows appended since the last call are one record (a snapshot: its rows in every table); flushes when a table's
   buffer could not take another record of that size, so that flushes fall between records (a record larger than a
   buffer is flushed within it) */
PETSC_EXTERN PetscErrorCode IOStreamEndRecord(IOStream);
PETSC_EXTERN PetscErrorCode IOStreamFlush(IOStream);
PETSC_EXTERN PetscErrorCode IOStreamDestroy(IOStream *); /* flushes first */
/* after an error: closes without a flush and without writing to the file; it keeps its last flush, or is removed
   when there was none */
PETSC_EXTERN PetscErrorCode IOStreamAbort(IOStream *);
PETSC_EXTERN PetscErrorCode IOStreamWriteAttributeReal(IOStream, const char *obj, const char *name, PetscReal);
PETSC_EXTERN PetscErrorCode IOStreamWriteAttributeInt(IOStream, const char *obj, const char *name, PetscInt);
PETSC_EXTERN PetscErrorCode IOStreamWriteAttributeString(IOStream, const char *obj, const char *name, const char *);
PETSC_EXTERN PetscErrorCode IOStreamWriteFilament(IOStream, const char *group, Filament);

/* Reading: "path[:k]" selects row k (negative counts from the end) of the positions of /orbit or /trajectory. */
PETSC_EXTERN PetscErrorCode IOReadTable(const char *path, const char *group, const char *name, PetscInt *rows,
                                        PetscInt *cols, PetscReal **data);
/* row k of the table only (*data: cols values, PetscFree by the caller); *rows: the table's rows */
PETSC_EXTERN PetscErrorCode IOReadTableRow(const char *path, const char *group, const char *name, PetscInt k,
                                           PetscInt *rows, PetscInt *cols, PetscReal **data);
PETSC_EXTERN PetscErrorCode IOReadState(Filament, const char *spec, PetscReal R[], PetscReal *t, char group[],
                                        size_t glen);
PETSC_EXTERN PetscErrorCode IOReadAttributeReal(const char *path, const char *obj, const char *name, PetscReal *);
/* Fails with one message when path is missing, not HDF5, or damaged so that HDF5 cannot open it. */
PETSC_EXTERN PetscErrorCode IOCheckInputFile(const char *path);
/* Whether path is an HDF5 file that holds the object obj ("/a/b"); false, without a message, for a missing file, one
   that is not HDF5 or one that HDF5 cannot open. */
PETSC_EXTERN PetscErrorCode IOFileHasObject(const char *path, const char *obj, PetscBool *has);
/* Runs a call that reads the input file of option opt; its error comes back as one error with the same code and
   the message "<opt>: <message>" (unchanged when it names opt already). */
#define IOCallOption(opt, ...) \
  do { \
    PetscErrorCode ierr_io_; \
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, NULL)); \
    ierr_io_ = (__VA_ARGS__); \
    PetscCall(PetscPopErrorHandler()); \
    if (ierr_io_) PetscCall(IOOptionError(opt, ierr_io_)); \
  } while (0)
PETSC_EXTERN PetscErrorCode IOOptionError(const char *opt, PetscErrorCode);
