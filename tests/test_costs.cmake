# Read by ctest after the discovered tests (TEST_INCLUDE_FILES, tests/CMakeLists.txt): the
# tests that take longest get a COST, so `ctest -j` starts them first also in a fresh build
# directory, which has no Testing/Temporary/CTestCostData.txt yet (the test command on a fresh
# clone, .ci/run). Without it the tests start in declaration order and a long test declared
# late leaves one core idle at the end. Figures: seconds measured on the 2-core machine
# (Release / sanitizer build, whichever is larger); only their order matters. Blender.inspect
# (tests/CMakeLists.txt) and FuzzReaders.* (tools/fuzz) are defined after this file is read and
# get their COST where they are defined.
set(_sfcarve_costs
  "DirtyModels.CarveToClosedMeshesOfTheUnionWithinTheSizeBound" 77
  "Repair.SameResultAtOneAndTwoThreads" 10
  "PrusaSlicer.OpenScanLikeModelStandsAsPredicted" 31
  "BaseCutSearch.SolidScanBisectionAndCarvesMeasureOneSurface" 30
  "Samples/CarveSpinSample.SpinsAfterCarvingAndPassesVerify/top_bump" 32
  "FloatSamples.EachSinksSolidAndFloatsUprightCarved" 18
  "BaseCutSearch.AutoCutStandsWithTheMarginAndNothingMuchSmallerDoes" 30
  "Reliability.TruncatedFileOfEveryFormatExitsTwoAndWritesNothing" 27
  "Samples/CarveSpinSample.SpinsAfterCarvingAndPassesVerify/top_tilted" 23
  "Samples/CarveSpinSample.SpinsAfterCarvingAndPassesVerify/yoyo" 23
  "BaseCutSearch.ScanSampleWithoutCutExitsThreeAndNamesACutDepth" 22
  "Lattice.ClassificationIsConservative" 21
  "Repair.OverlappingCopiesBecomeTheirUnion" 15
  "Repair.SelfIntersectingShellComesFromTheLevelSetWithinHalfAVoxel" 9
  "PrusaSlicer.CarvedTowerThreeMfCarriesItsSettingsAndStands" 19
  "Samples/CarveSample.StandsAfterCarving/\"tower\"" 17
  "Reliability.FarFromTheOriginCarvesLikeAtTheOrigin" 15
  "PrusaSlicer.SparseInfillCarvePrintsWherePredicted" 13
  "Cura.CarveForCuraStandsAsPrintedAtTwentyPercent" 14
  "Cura.SolidCarveStandsAsPrintedAtFullInfill" 12
  "PrintCarve.InfillModelBeatsTheSolidOptimumUnderTheInfillModel" 11
  "PrintModel.BoxBandMomentsMatchMidpointRule" 10
  "Refine.LocalPassesMatchFullRescans" 9
  "Reliability.AnInterruptedRunNeverReplacesACompletedOutput" 9
  "Cli.VoxelizeBadInputs" 9
  "Cli.OpenOrFlippedMeshIsRepairedWithAWarning" 8
  "VerifyPrint.VerdictsAreStableUnderRotationShiftAndResolution" 8
  "CarveCli.OneAndTwoThreadsWriteTheSameBytes" 7)
list(LENGTH _sfcarve_costs _n)
math(EXPR _last "${_n} - 1")
foreach(_i RANGE 0 ${_last} 2)
  math(EXPR _j "${_i} + 1")
  list(GET _sfcarve_costs ${_i} _name)
  list(GET _sfcarve_costs ${_j} _cost)
  # ctest ignores a name of this list that is not a test (renamed, or not in this build).
  set_tests_properties("${_name}" PROPERTIES COST ${_cost})
endforeach()
