# cell::supervisor_grpc (the Supervisor service); see CMakeLists.txt
