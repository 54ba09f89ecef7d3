from pdr_lib.cli.main import console_main

console_main()
