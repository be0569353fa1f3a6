from haulcli.cli import main

main()
