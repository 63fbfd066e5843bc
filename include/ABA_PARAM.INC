C     deform's stand-in for the Abaqus include file of the same name, so that an
C     existing UMAT that starts with  INCLUDE 'ABA_PARAM.INC'  compiles unchanged
C     (gfortran -I <deform>/include ...): implicit double precision, 4-byte INTEGER.
      IMPLICIT REAL*8(A-H,O-Z)
