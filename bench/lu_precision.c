/* lu_precision.c: issue #2, what a single-precision LU could save at N = 256 (n = 513): dgetrf and sgetrf (with the
   copy/convert of the matrix that each needs), dgemv (one refinement residual) and sgetrs/dgetrs, averaged over 200/2000
   repetitions on a diagonally dominant random matrix.
   build and run: gcc -O2 bench/lu_precision.c -o lu_precision -llapack -lblas && ./lu_precision 513 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
void dgetrf_(int*,int*,double*,int*,int*,int*);
void sgetrf_(int*,int*,float*,int*,int*,int*);
void dgetrs_(char*,int*,int*,double*,int*,int*,double*,int*,int*);
void sgetrs_(char*,int*,int*,float*,int*,int*,float*,int*,int*);
void dgemv_(char*,int*,int*,double*,double*,int*,double*,int*,double*,double*,int*);
static double now(){struct timespec t;clock_gettime(CLOCK_MONOTONIC,&t);return t.tv_sec+1e-9*t.tv_nsec;}
int main(int argc,char**argv){int n=argc>1?atoi(argv[1]):513,reps=200,info,one=1;
 double *A=malloc(sizeof(double)*n*n),*W=malloc(sizeof(double)*n*n),*b=malloc(8*n),*x=malloc(8*n);float *F=malloc(4*n*n),*fb=malloc(4*n);int*ip=malloc(4*n);
 srand(1);for(int i=0;i<n*n;i++)A[i]=rand()/(double)RAND_MAX-0.5;for(int i=0;i<n;i++)A[i+i*n]+=n;
 double t=now();for(int r=0;r<reps;r++){for(int i=0;i<n*n;i++)W[i]=A[i];dgetrf_(&n,&n,W,&n,ip,&info);}printf("dgetrf+copy %.3f ms\n",(now()-t)/reps*1e3);
 t=now();for(int r=0;r<reps;r++){for(int i=0;i<n*n;i++)F[i]=(float)A[i];sgetrf_(&n,&n,F,&n,ip,&info);}printf("sgetrf+convert %.3f ms\n",(now()-t)/reps*1e3);
 char N='N';double al=-1,be=1;t=now();for(int r=0;r<reps*10;r++){dgemv_(&N,&n,&n,&al,A,&n,x,&one,&be,b,&one);}printf("dgemv %.4f ms\n",(now()-t)/reps/10*1e3);
 t=now();for(int r=0;r<reps*10;r++){sgetrs_(&N,&n,&one,F,&n,ip,fb,&n,&info);}printf("sgetrs %.4f ms\n",(now()-t)/reps/10*1e3);
 t=now();for(int r=0;r<reps*10;r++){dgetrs_(&N,&n,&one,W,&n,ip,b,&n,&info);}printf("dgetrs %.4f ms\n",(now()-t)/reps/10*1e3);
}
