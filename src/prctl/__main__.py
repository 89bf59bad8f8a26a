from prctl.cli.app import main

main()
