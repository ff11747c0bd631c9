# cell::supervisor_port (GrpcCellPort); see CMakeLists.txt
